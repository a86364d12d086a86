"""`wayframe annotate`: the keyboard-only Textual annotation UI. The only package that imports
Textual (and Rich); its editing model (`annotate.state`) and model adapter (`annotate.suggest`) do not.
"""
