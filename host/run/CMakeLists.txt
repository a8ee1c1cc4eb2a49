# host/run
