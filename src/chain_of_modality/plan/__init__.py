"""Plans: the skill vocabulary, the `TaskPlan` / `Step` schema and its canonical text."""

from chain_of_modality.plan.schema import Step, TaskPlan, load_plan, save_plan
from chain_of_modality.plan.skills import SKILLS, SKILLS_BY_NAME

__all__ = ["SKILLS", "SKILLS_BY_NAME", "Step", "TaskPlan", "load_plan", "save_plan"]
