"""Training the agents: ``train(TrainConfig(...)) -> TrainResult``, the batched training env, hyperparameters.

Loading and acting need none of this (:mod:`agents`); ``sbw-train`` and ``sbw-tune``
are the command lines of :func:`~agents.training.train.train` and
:mod:`agents.training.tune`.
"""
