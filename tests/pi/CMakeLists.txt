# brat-node's parts (firmware/pi, docs/brat.md) and common/hmac_sha256 against fakes (firmware/pi/fakes):
# a scripted SSC-32 link, a fake I2C bus, in-memory host queues; no hardware, no processes.
gaitlab_add_test(test_pi LABEL unit
  SOURCES test_brat_config.cpp test_ssc32_driver.cpp test_mpu6050.cpp test_brat_hal.cpp
          test_host_link.cpp test_hmac_sha256.cpp
  LIBS gaitlab_pi gaitlab_pi_fakes)
# The real brat-node binary (--self-test, usage errors and exit codes, a live session against a
# pty SSC-32, a socket MPU6050 and TCP hosts, who owns the session) and the tty backends on ptys.
gaitlab_add_test(test_pi_binary LABEL integration
  SOURCES test_brat_node_binary.cpp test_brat_node_live.cpp test_brat_node_owner.cpp
  LIBS gaitlab_pi gaitlab_pi_fakes Threads::Threads util)
add_dependencies(test_pi_binary brat-node)
# hostd against the real brat-node over TCP: --secret-file and --take-over as the operator meets them.
gaitlab_add_test(test_pi_hostd LABEL integration
  SOURCES test_hostd_brat_node.cpp
  LIBS gaitlab_pi gaitlab_pi_fakes Threads::Threads util)
add_dependencies(test_pi_hostd brat-node hostd)
