# hostd: transports and sessions (link/), learners (learn/), robot + task environments (env/),
# run directories (run/), and the CLI (app/).
add_subdirectory(link)
add_subdirectory(learn)
add_subdirectory(env)
add_subdirectory(run)
add_subdirectory(app)
