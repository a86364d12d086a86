"""`wayframe annotate`: the keyboard-only Textual annotation UI. The only package that imports
Textual (and Rich); its session (`annotate.session`), editing model (`annotate.state`), queue order
(`annotate.queue_order`) and model adapter (`annotate.suggest`) do not.
"""
