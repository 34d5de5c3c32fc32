"""Task layer: task files, the task manager, goals and their plans, and run traces.

Modules: ``task_file`` (:class:`Task`, loading; with ``yaml_document`` and ``task_schema``),
``task_manager`` (:class:`TaskManager`), ``task_tree`` (building and explaining a task's tree),
``run_report`` (:class:`TaskReport`, :class:`TaskProgress`), ``run_control`` (pause, resume, preempt), ``simulators`` (a task's simulation
from the plugins' backends), ``trace`` (recording and reading; ``tree_structure``: the tree as data), ``planning`` (goals, PDDL,
planners, the executor that plans, runs and re-plans).
"""

from skiros.task.errors import TaskError
from skiros.task.run_control import RunControl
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
    "RunControl",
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
    "summarize_changes",
]
