"""How the modes of one configuration or of a sweep are found; they choose and call the engines:

- ``analysis``: one configuration on any path (multibody, lumped, banded), the model checks;
- ``batch``: the fast path of a sweep (one plan, batched assembly and modal solve, a pool);
- ``banded``: the refined screw at O(N) (block Lanczos, Sturm count);
- ``frf``: receptance and dynamic stiffness by modal superposition.
"""
