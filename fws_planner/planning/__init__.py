"""Planning on force workspaces: search graph, paths, stances and charts, climbs, the FW cache."""
