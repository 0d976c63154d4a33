"""The local costmap: rolling obstacle layer from scans, costmap_2d inflation, recorded grids."""
