# End-to-end tests of the stepcal program: run the real binary, check its output.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_*.cpp)
foreach(file IN LISTS cli_tests)
  get_filename_component(name ${file} NAME_WE)
  add_executable(${name} ${file})
  target_link_libraries(${name} PRIVATE doctest_main stepcal::xbus nlohmann_json::nlohmann_json stepcal_options)
  target_compile_definitions(${name} PRIVATE
    STEPCAL_EXE="$<TARGET_FILE:stepcal>"
    STEPCAL_SHARED_DIR="${STEPCAL_SHARED_DIR}"
    STEPCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} stepcal)
  stepcal_use_test_pch(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()
# The storage commands' test also sets up databases through the library.
if(TARGET test_cli_storage)
  target_link_libraries(test_cli_storage PRIVATE stepcal::storage)
endif()
# process, evaluate and calibrate set up stored walks through the storage library; the
# process test also checks units of the app (device clock, ENU → geodetic).
foreach(name test_cli_process test_cli_evaluate test_cli_calibrate)
  if(TARGET ${name})
    target_link_libraries(${name} PRIVATE stepcal::storage)
  endif()
endforeach()
if(TARGET test_cli_process)
  target_link_libraries(test_cli_process PRIVATE stepcal_app_lib)
endif()
# record and navigate check the stored walks and set up profiles through the library.
foreach(t test_cli_record test_cli_navigate)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE stepcal::storage)
  endif()
endforeach()
# The demo flow runs the simulated pair over pseudo-terminals end to end: hardware in the loop.
if(TARGET test_cli_demo)
  set_tests_properties(test_cli_demo PROPERTIES LABELS hil TIMEOUT 600)
endif()
