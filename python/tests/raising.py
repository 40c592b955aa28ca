"""A Python allocator that fails (test_agent.py): the greedy (examples/python/greedy.py) until tick 20."""

from greedy import Greedy


class Raising(Greedy):
    name = "python"

    def decide(self, turn):
        if turn["tick"] == 20:
            return 1 / 0
        return super().decide(turn)
