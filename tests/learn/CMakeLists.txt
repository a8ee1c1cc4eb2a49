# tests/learn: filled by its module's owner
