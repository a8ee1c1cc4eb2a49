# host/link
