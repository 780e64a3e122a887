"""Policies shipped with sparsevis (``sparsevis.load_policy("<name>")``); one directory each."""
