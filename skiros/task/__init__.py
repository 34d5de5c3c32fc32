"""Task layer: YAML task files, the task manager and run traces (goal planning: issue [PLANNING])."""

from skiros.task.run_report import TaskProgress, TaskReport
from skiros.task.task_file import Task, TaskSource, load_task, parse_task
from skiros.task.task_manager import TaskManager, default_trace_path
from skiros.task.task_schema import TASK_SCHEMA
from skiros.task.task_tree import BuiltTask, diagnose
from skiros.task.trace import TraceError, TraceRecorder, read_trace, summarize_changes
from skiros.task.yaml_document import TaskFileError

__all__ = [
    "TASK_SCHEMA",
    "BuiltTask",
    "Task",
    "TaskFileError",
    "TaskManager",
    "TaskProgress",
    "TaskReport",
    "TaskSource",
    "TraceError",
    "TraceRecorder",
    "default_trace_path",
    "diagnose",
    "load_task",
    "parse_task",
    "read_trace",
    "summarize_changes",
]
