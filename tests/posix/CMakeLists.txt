# common/posix: the serial setup hostd and brat-node share, on real ptys (hence integration: the
# kernel's tty layer, no processes). The termios2 readback is tests/link's, independent of the code
# under test.
gaitlab_add_test(test_posix_serial LABEL integration
  SOURCES test_serial_tty.cpp ${PROJECT_SOURCE_DIR}/tests/link/baud_readback.cpp
  LIBS gaitlab_posix_serial util)
