"""All file I/O of umpc: atomic writes, artifact reading, resumable run chunks."""
