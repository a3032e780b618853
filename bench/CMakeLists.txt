# Benchmarks: measured, written to docs/performance.md by bench/run.sh; never tests.
add_executable(bench_xbus_decode bench_xbus_decode.cpp)
target_link_libraries(bench_xbus_decode PRIVATE stepcal::xbus fmt::fmt stepcal_options)
target_compile_definitions(bench_xbus_decode PRIVATE STEPCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(TARGET stepcal::sim)
  add_executable(bench_sim bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE stepcal::sim fmt::fmt stepcal_options)
endif()

if(TARGET stepcal::device AND TARGET stepcal::sim)
  add_executable(bench_device_latency bench_device_latency.cpp)
  target_link_libraries(bench_device_latency PRIVATE stepcal::device stepcal::sim fmt::fmt stepcal_options)
endif()

if(TARGET stepcal::storage)
  add_executable(bench_storage bench_storage.cpp)
  target_link_libraries(bench_storage PRIVATE stepcal::storage stepcal::xbus fmt::fmt stepcal_options)
endif()

if(TARGET stepcal::nav_foot AND TARGET stepcal::sim)
  add_executable(bench_foot bench_foot.cpp)
  target_link_libraries(bench_foot PRIVATE stepcal::nav_foot stepcal::sim fmt::fmt stepcal_options)
endif()

if(TARGET stepcal::nav_calibration AND TARGET stepcal::sim)
  add_executable(bench_pocket bench_pocket.cpp)
  target_link_libraries(bench_pocket PRIVATE stepcal::nav_calibration stepcal::sim fmt::fmt stepcal_options)
endif()

# The program end to end (import, calibrate, process, evaluate, record) as child processes.
if(TARGET stepcal)
  add_executable(bench_end_to_end bench_end_to_end.cpp)
  target_link_libraries(bench_end_to_end PRIVATE fmt::fmt stepcal_options)
  add_dependencies(bench_end_to_end stepcal)
endif()

# Stride detection on realistic walks (the tests' recordings and matching).
if(TARGET stepcal_app_lib AND TARGET stepcal::sim)
  add_executable(bench_realistic bench_realistic.cpp)
  target_include_directories(bench_realistic PRIVATE ${PROJECT_SOURCE_DIR}/tests/realistic)
  target_link_libraries(bench_realistic PRIVATE stepcal_app_lib stepcal::sim stepcal_options)
endif()

# The paper reproduction and the foot INS on real data → docs/results.md (bench/paper/).
if(TARGET stepcal_app_lib)
  add_executable(bench_paper bench_paper.cpp paper/paper_experiment.cpp paper/stride_detection.cpp
    paper/realism_budget.cpp paper/real_foot_data.cpp paper/results_page.cpp paper/results_budget.cpp
    paper/results_differences.cpp paper/results_sections.cpp)
  target_include_directories(bench_paper PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(bench_paper PRIVATE stepcal_app_lib stepcal::sim fmt::fmt stepcal_options)
endif()

# Foot INS diagnostics on realistic walks (docs/foot-ins.md, "Lost samples"); not run by run.sh.
if(TARGET stepcal_app_lib AND TARGET stepcal::sim)
  add_executable(diag_foot diag_foot.cpp)
  target_include_directories(diag_foot PRIVATE ${PROJECT_SOURCE_DIR}/tests/realistic)
  target_link_libraries(diag_foot PRIVATE stepcal_app_lib stepcal::sim stepcal_options)
endif()
