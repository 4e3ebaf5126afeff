"""Placeholder: being written."""
from dataclasses import dataclass

@dataclass
class Config:
    pass
