# tests/link: filled by its module's owner
