"""Command-line interface (``prfplan``)."""
