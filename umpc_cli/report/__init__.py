"""Reports: artifact documents (JSON) and the HTML report."""
