# tests/link: transports and the session against a scripted fake board. The session tests run in
# simulated time (sim_rig.hpp, sim_wire.hpp): exact times, no sleeps. test_link also keeps the
# real ports (ptys, a loopback TCP socket) and the session's reader thread on the wall clock, with
# generous limits and no measured windows: integration.
gaitlab_add_test(test_link LABEL integration
  SOURCES test_link.cpp fake_board.cpp sim_wire.cpp baud_readback.cpp
  LIBS gaitlab_link gaitlab_common util)

# Losses and latency on picked frames (sim_wire.hpp): retransmission, re-handshakes, auth.
gaitlab_add_test(test_session_recovery LABEL unit
  SOURCES test_session_recovery.cpp fake_board.cpp sim_wire.cpp
  LIBS gaitlab_link gaitlab_common util)

# The same session against the real node core (firmware/core) on a simulated board and line.
gaitlab_add_test(test_link_node LABEL unit
  SOURCES test_link_node.cpp sim_wire.cpp
  LIBS gaitlab_link gaitlab_node gaitlab_common util)

# What a read of nothing means on a tty and on a socket (real ptys).
gaitlab_add_test(test_fd_io LABEL integration
  SOURCES test_fd_io.cpp
  LIBS gaitlab_link gaitlab_common util)

# The clocks, and a session on a simulated clock that nothing moves but its own waits.
gaitlab_add_test(test_clock LABEL unit
  SOURCES test_clock.cpp
  LIBS gaitlab_link)

# The round-trip estimator and the back-off schedule: pure arithmetic.
gaitlab_add_test(test_rtt_estimator LABEL unit
  SOURCES test_rtt_estimator.cpp
  LIBS gaitlab_link)

# A re-open reaches the pty of the first open, not one that took its number (real ptys).
gaitlab_add_test(test_pty_identity LABEL integration
  SOURCES test_pty_identity.cpp
  LIBS gaitlab_link util)

# hostd's in-process emulator on the session's simulated clock (lockstep, no injected heartbeats).
if(TARGET gaitlab_emu)
  gaitlab_add_test(test_inprocess LABEL unit
    SOURCES test_inprocess.cpp
    LIBS gaitlab_app gaitlab_link)
endif()
