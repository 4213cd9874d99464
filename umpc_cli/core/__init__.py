"""The pure numerical core: no file I/O, no printing, no global state, no global RNG."""
