"""Work off the GUI thread: file loads and long tasks, with progress, cancel and stale-result dropping."""
