"""The contact-motion classifier: model, AdaTerm, training, evaluation, streaming, export.

Layer: classifier (imports skin and data only).
"""

from smi_console.classifier.adaterm import AdaTerm as AdaTerm
from smi_console.classifier.checkpoint import ModelInfo as ModelInfo
from smi_console.classifier.checkpoint import load_model as load_model
from smi_console.classifier.checkpoint import read_info as read_info
from smi_console.classifier.checkpoint import save_model as save_model
from smi_console.classifier.evaluate import Metrics as Metrics
from smi_console.classifier.evaluate import compute_metrics as compute_metrics
from smi_console.classifier.evaluate import evaluate_model as evaluate_model
from smi_console.classifier.evaluate import predict as predict
from smi_console.classifier.export import export_onnx as export_onnx
from smi_console.classifier.model import ContactLSTM as ContactLSTM
from smi_console.classifier.model import ModelConfig as ModelConfig
from smi_console.classifier.model import count_parameters as count_parameters
from smi_console.classifier.sequences import Sequences as Sequences
from smi_console.classifier.sequences import make_sequences as make_sequences
from smi_console.classifier.sequences import stratified_split as stratified_split
from smi_console.classifier.stream import StreamingClassifier as StreamingClassifier
from smi_console.classifier.train import EpochReport as EpochReport
from smi_console.classifier.train import TrainConfig as TrainConfig
from smi_console.classifier.trainer import TrainResult as TrainResult
from smi_console.classifier.trainer import fit as fit
