"""The main window: composition of the panels, menus and actions, file opening, exports."""
