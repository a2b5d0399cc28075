"""The capture dock: device form, body places, live plots and the live preview in the 3D view."""
