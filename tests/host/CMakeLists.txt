# tests/host: filled by its module's owner
