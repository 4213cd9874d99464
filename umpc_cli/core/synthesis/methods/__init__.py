"""One module per method; each registers its design function by name on import."""
