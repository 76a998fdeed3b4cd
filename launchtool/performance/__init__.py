"""`launchtool performance`: the payload a vehicle carries to each orbit of a grid, with a
reserve held (docs/performance.md)."""
