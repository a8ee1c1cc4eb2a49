# host/env
