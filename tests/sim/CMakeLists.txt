# tests/sim: filled by its module's owner
