# host/config: what every configuration section shares: ConfigFields (read, validate and write a
# section key by key), ConfigError (hostd exits 2 naming the key and the value), and crash-safe JSON
# files. Header-only; the learners, the tasks, the run store and the CLI all depend on it.
add_library(gaitlab_config INTERFACE)
target_include_directories(gaitlab_config INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_config INTERFACE nlohmann_json::nlohmann_json)
