"""Component and event declarations: data only, no behaviour."""
