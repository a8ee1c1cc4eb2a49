# tests/integration: filled by its module's owner
