"""Agents: sensors, mobility, durability, the agent specification and its state."""

from scoutsim.agent.body import AgentSpec, Durability, Mobility, default_agent
from scoutsim.agent.sensors import SENSORS, Sensor, default_sensors, resolve_sensors
from scoutsim.agent.state import AgentState, ElementState, QuadrantState

__all__ = [
    "SENSORS",
    "AgentSpec",
    "AgentState",
    "Durability",
    "ElementState",
    "Mobility",
    "QuadrantState",
    "Sensor",
    "default_agent",
    "default_sensors",
    "resolve_sensors",
]
