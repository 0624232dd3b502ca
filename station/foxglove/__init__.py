"""Foxglove on the station side: the log exporter (`cerberus log export --foxglove`) and the layout file."""
