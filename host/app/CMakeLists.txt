# host/app
