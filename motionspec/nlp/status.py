"""The small set of outcomes every solver route maps to.

| status | meaning | exit code |
| --- | --- | --- |
| optimal | converged to the requested tolerance | 0 |
| acceptable | converged to IPOPT's looser "acceptable" tolerance | 0 (with a warning) |
| infeasible | the solver concluded (locally) that the constraints cannot all hold | 3 |
| iteration_limit | stopped by an iteration or time budget before converging | 3 |
| error | any other failure (numerical trouble, invalid problem) | 3 |
| constraints_violated | the solver reported success, but a written constraint row exceeds the feasibility tolerance | 3 |
| interrupted | stopped by SIGINT (Ctrl-C) or SIGTERM; the result is the iterate it had reached | 130 / 143 |
"""

from __future__ import annotations

from enum import Enum


class Status(str, Enum):
    OPTIMAL = "optimal"
    ACCEPTABLE = "acceptable"
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration_limit"
    ERROR = "error"
    CONSTRAINTS_VIOLATED = "constraints_violated"
    INTERRUPTED = "interrupted"

    @property
    def converged(self) -> bool:
        return self in (Status.OPTIMAL, Status.ACCEPTABLE)


# IPOPT ApplicationReturnStatus codes (IpReturnCodes_inc.h) -> motionspec status.
IPOPT_STATUS = {
    0: Status.OPTIMAL,  # Solve_Succeeded
    1: Status.ACCEPTABLE,  # Solved_To_Acceptable_Level
    2: Status.INFEASIBLE,  # Infeasible_Problem_Detected
    3: Status.ERROR,  # Search_Direction_Becomes_Too_Small
    4: Status.ERROR,  # Diverging_Iterates
    5: Status.INTERRUPTED,  # User_Requested_Stop: the intermediate callback asked to stop (SIGINT/SIGTERM)
    6: Status.ACCEPTABLE,  # Feasible_Point_Found (square problems)
    -1: Status.ITERATION_LIMIT,  # Maximum_Iterations_Exceeded
    -2: Status.INFEASIBLE,  # Restoration_Failed: no feasible point found from here
    -3: Status.ERROR,  # Error_In_Step_Computation
    -4: Status.ITERATION_LIMIT,  # Maximum_CpuTime_Exceeded
    -5: Status.ITERATION_LIMIT,  # Maximum_WallTime_Exceeded
    -10: Status.ERROR,  # Not_Enough_Degrees_Of_Freedom
    -11: Status.ERROR,  # Invalid_Problem_Definition
    -12: Status.ERROR,  # Invalid_Option
    -13: Status.ERROR,  # Invalid_Number_Detected
}


def from_ipopt(code: int) -> Status:
    return IPOPT_STATUS.get(int(code), Status.ERROR)
