"""Episodes for imitation learning: demonstrations recorded tick by tick through the skin
loop, stored one folder each, and exported as a LeRobot dataset (docs/episodes.md).

:class:`EpisodeWriter` records and stores; :func:`read_episodes` reads back;
:func:`smi_console.episodes.lerobot.export_lerobot` writes the LeRobot v3 dataset
(it needs ``pyarrow`` and ``pandas``, imported only there).
"""

from smi_console.episodes.format import EpisodeMeta as EpisodeMeta
from smi_console.episodes.read import Episode as Episode
from smi_console.episodes.read import EpisodeSummary as EpisodeSummary
from smi_console.episodes.read import iter_episodes as iter_episodes
from smi_console.episodes.read import read_episode as read_episode
from smi_console.episodes.read import read_episodes as read_episodes
from smi_console.episodes.read import read_summary as read_summary
from smi_console.episodes.read import summaries as summaries
from smi_console.episodes.record import EpisodeWriter as EpisodeWriter
