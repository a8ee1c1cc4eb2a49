# The node state machine (firmware/core) against a fake board and a fake host; no processes, no pty.
gaitlab_add_test(test_node LABEL unit SOURCES test_node.cpp test_node_link.cpp LIBS gaitlab_node)
