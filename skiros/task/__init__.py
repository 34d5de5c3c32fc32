"""Task layer: YAML task files, the task manager and run traces (goal planning: issue [PLANNING])."""

from skiros.task.errors import TaskError
from skiros.task.task_file import TASK_SCHEMA, Task, TaskFileError, TaskSource, load_task, parse_task
from skiros.task.task_manager import BuiltTask, TaskManager, TaskProgress, TaskReport, default_trace_path, diagnose
from skiros.task.trace import TraceError, TraceRecorder, read_trace, render_trace, summarize_changes

__all__ = [
    "TASK_SCHEMA",
    "BuiltTask",
    "Task",
    "TaskError",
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
    "render_trace",
    "summarize_changes",
]
