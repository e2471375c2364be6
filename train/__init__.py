"""Learned residual policies on top of the inner loops (stable-baselines3, extra ``train``).

``residual.train`` trains a residual current policy on the batched four-poster
environment over ISO 8608 training roads (the bundled IRI-170 road is held out);
``evaluation.evaluate`` compares the base loop alone with base + residual on the held-out
road (Table 5-1 and 5-3 metrics); ``settings`` holds the settings of both (the options of
``roadsim train`` and ``roadsim evaluate``, the sweep targets'). Bundled policies live in
``train/policies``.
"""
