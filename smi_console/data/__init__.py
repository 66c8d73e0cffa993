"""Datasets: the embedded store, generation, its integrity check, splits and import/export.

Public names are re-exported here; the modules behind them may move.
"""

from smi_console.data.check import CheckReport as CheckReport
from smi_console.data.codec import CODECS as CODECS
from smi_console.data.codec import Codec as Codec
from smi_console.data.generate import GenerateConfig as GenerateConfig
from smi_console.data.generate import GenerateSummary as GenerateSummary
from smi_console.data.generate import generate as generate
from smi_console.data.generate import generate_dataset as generate_dataset
from smi_console.data.generate import iter_generate as iter_generate
from smi_console.data.generate import plan_jobs as plan_jobs
from smi_console.data.generate import run_job as run_job
from smi_console.data.meta import SOURCES as SOURCES
from smi_console.data.meta import SUPPORTS as SUPPORTS
from smi_console.data.meta import TrajectoryMeta as TrajectoryMeta
from smi_console.data.plot import plot_dataset as plot_dataset
from smi_console.data.plot import plot_trajectory as plot_trajectory
from smi_console.data.portable import ExportSummary as ExportSummary
from smi_console.data.portable import export_dataset as export_dataset
from smi_console.data.portable import import_dataset as import_dataset
from smi_console.data.portable import import_new_store as import_new_store
from smi_console.data.records import Arrays as Arrays
from smi_console.data.records import Edit as Edit
from smi_console.data.records import Trajectory as Trajectory
from smi_console.data.records import TrajectoryRecord as TrajectoryRecord
from smi_console.data.schema import SCHEMA_VERSION as SCHEMA_VERSION
from smi_console.data.split import Split as Split
from smi_console.data.split import stratified_split as stratified_split
from smi_console.data.store import COUNT_BY as COUNT_BY
from smi_console.data.store import CountBy as CountBy
from smi_console.data.store import Store as Store
