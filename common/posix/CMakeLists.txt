# A serial port opened raw at any baud rate: hostd's serial transport (host/link) and brat-node's
# host link and SSC-32 port (firmware/pi) set their ttys up through this one helper. Linux only (it
# uses termios2 for rates without a Bxxx constant), so neither the AVR nor a freestanding build has it.
add_library(gaitlab_posix_serial STATIC serial_tty.cpp termios2_baud.cpp)
target_include_directories(gaitlab_posix_serial PUBLIC ${PROJECT_SOURCE_DIR})
