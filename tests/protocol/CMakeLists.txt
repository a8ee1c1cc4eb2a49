# tests/protocol: filled by its module's owner
