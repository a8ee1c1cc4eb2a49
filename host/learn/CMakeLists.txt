# host/learn
