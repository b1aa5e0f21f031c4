"""RL baselines shipped with dfgym (installed as ``dfgym.baselines``).

``configs/<env name>.toml``: the training recipe of each env (decision period, evaluation
episodes, hyperparameters per algorithm); ``agents/<name>/``: the shipped agents, each an SB3
``model.zip`` with its ``run.json`` (how it was trained) and ``card.md`` (results, learning curve);
``train.py``: the training entry point (``python baselines/train.py`` = ``dfgym train``).
"""
