"""Task plugins: parametric environments (``mujoco.py``: the six robots of the UOR-RL paper)."""
