"""Where skin frames come from, one module per source behind one protocol (:mod:`.base`).

- :mod:`.sim`: the simulated patches, touched by the simulated operator hands;
- :mod:`.replay`: stored frames (a store or a ``.npy``) played back;
- :mod:`.network`: frames over UDP from the patches' driver (:mod:`.wire`, the protocol);
- :mod:`.bag`: a ROS 2 bag (sqlite3 or MCAP storage) played back.

:mod:`.spec` names them on the command line and opens them with the robot they drive.
The live loop does not know which one it reads.
"""

from smi_console.sources.base import FrameSource as FrameSource
from smi_console.sources.base import Injection as Injection
from smi_console.sources.base import SourceFrame as SourceFrame
from smi_console.sources.base import SourceKind as SourceKind
from smi_console.sources.base import SourceStatus as SourceStatus
from smi_console.sources.base import StreamStats as StreamStats
from smi_console.sources.intents import Inject as Inject
from smi_console.sources.intents import Poke as Poke
from smi_console.sources.intents import StopInject as StopInject
from smi_console.sources.spec import SourceSpec as SourceSpec
from smi_console.sources.spec import open_live as open_live
from smi_console.sources.spec import open_source as open_source
from smi_console.sources.spec import parse_source as parse_source
