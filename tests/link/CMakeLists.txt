# tests/link: transports and the session against a scripted fake board on a pty (and a loopback
# TCP socket). Integration: real ptys, threads and wall-clock timeouts.
gaitlab_add_test(test_link LABEL integration
  SOURCES test_link.cpp fake_board.cpp baud_readback.cpp
  LIBS gaitlab_link gaitlab_common util)

# The same session against the real node core (firmware/core) behind a pty.
gaitlab_add_test(test_link_node LABEL integration
  SOURCES test_link_node.cpp
  LIBS gaitlab_link gaitlab_node gaitlab_common util)
