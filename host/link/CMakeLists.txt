# host/link: transports (serial through common/posix, TCP), the clock and the session that implements Robot.
add_library(gaitlab_link STATIC clock.cpp transport.cpp fd_io.cpp session.cpp
  session_requests.cpp pty_identity.cpp)
target_include_directories(gaitlab_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_link PUBLIC gaitlab_common gaitlab_posix_serial Boost::headers Threads::Threads)
