"""The operator console: FastAPI app and routers, viser 3D view, background training jobs."""

from smi_console.server.app import create_app as create_app
from smi_console.server.config import ServerConfig as ServerConfig
from smi_console.server.idle import IdleLoop as IdleLoop
from smi_console.server.jobs import TrainingJobs as TrainingJobs
from smi_console.server.live import LiveLoop as LiveLoop
from smi_console.server.registry import ModelRegistry as ModelRegistry
from smi_console.server.registry import ModelVersion as ModelVersion
from smi_console.server.state import ConsoleState as ConsoleState
