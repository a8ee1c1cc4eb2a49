# The emulated robots: ODE models with sensor and actuator models (mega/), and the emulator that runs
# the node core on a simulated HAL, over a pty or in-process (emu/); a fault-injecting link (faultlink/).
add_subdirectory(mega)
add_subdirectory(emu)
add_subdirectory(avr)
add_subdirectory(walker)
add_subdirectory(brat)
add_subdirectory(devices)
add_subdirectory(faultlink)
