"""Entry point of the ``skills`` plugin library; the skill hooks arrive with issue [SKILLS]."""
