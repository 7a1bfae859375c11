"""symgrasp.reporting: what the records say (layer 4): Wilson intervals and rates, the
Markdown summary, its plots, the friction tables and the HTML report with its gallery."""
