# sim/emu: the node core on a simulated HAL (in-process library) and the pty program gaitlab-emu.
add_library(gaitlab_emu STATIC emulator.cpp sim_hal.cpp brat_sim_hal.cpp brat_rig.cpp)
target_include_directories(gaitlab_emu PUBLIC ${PROJECT_SOURCE_DIR})
# The Mega's joints are the firmware's StepperBank (gaitlab_mega_logic), the BRAT's its Ssc32Driver (gaitlab_pi).
target_link_libraries(gaitlab_emu PUBLIC gaitlab_node gaitlab_pi gaitlab_mega_logic gaitlab_sim_mega gaitlab_sim_brat gaitlab_sim_devices
  nlohmann_json::nlohmann_json)

add_executable(gaitlab-emu main.cpp)
target_link_libraries(gaitlab-emu PRIVATE gaitlab_emu gaitlab_pty CLI11::CLI11)

# The pty side of an emulated serial port and the benches' host frames, shared with sim/avr.
add_library(gaitlab_pty STATIC pty_port.cpp)
target_include_directories(gaitlab_pty PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_pty PUBLIC gaitlab_common nlohmann_json::nlohmann_json util)
