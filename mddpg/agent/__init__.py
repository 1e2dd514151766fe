"""Networks, replay buffer, state normaliser and the MDDPG update (torch; no env imports)."""

from mddpg.agent.ddpg import DDPG, DDPGConfig
from mddpg.agent.networks import Actor, Critic, NetworkConfig
from mddpg.agent.normalizer import BoundsNormalizer
from mddpg.agent.replay import Batch, ReplayBuffer

__all__ = [
    "DDPG",
    "Actor",
    "Batch",
    "BoundsNormalizer",
    "Critic",
    "DDPGConfig",
    "NetworkConfig",
    "ReplayBuffer",
]
