"""Robot programs: validation against an AST allow-list and sandboxed execution in a child process."""

from chain_of_modality.codegen.errors import ProgramRejectedError, SandboxError
from chain_of_modality.codegen.sandbox import Limits, ProgramResult, run_program
from chain_of_modality.codegen.validate import SAFE_BUILTINS, validate_program

__all__ = [
    "SAFE_BUILTINS",
    "Limits",
    "ProgramRejectedError",
    "ProgramResult",
    "SandboxError",
    "run_program",
    "validate_program",
]
