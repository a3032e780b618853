# drivers/transport: byte transports behind one asynchronous interface (transport.hpp):
# in-memory pipe, pseudo-terminal, serial, USB, recording and replay. Every source in src/ belongs to the library.
file(GLOB STEPCAL_TRANSPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(stepcal_transport ${STEPCAL_TRANSPORT_SOURCES})
add_library(stepcal::transport ALIAS stepcal_transport)
target_include_directories(stepcal_transport PUBLIC include)
target_link_libraries(stepcal_transport
  PUBLIC tl::expected Boost::headers Boost::system PkgConfig::LIBUSB
  PRIVATE stepcal_options util fmt::fmt)
# <asm/termbits.h> (termios2, for any baud rate) and <termios.h> both define struct
# termios: that file is never compiled in one unit with the others.
set_source_files_properties(src/serial_speed.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
