# tests/node: filled by its module's owner
