"""Systems: one per module; each declares the components and events it touches."""
