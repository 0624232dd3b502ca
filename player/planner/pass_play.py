"""Passing in games (issue 17): the team's side of a pass in the multi-layer planner (`--planner soccer`).

One PassPlay per planner keeps what outlives a role: the pass we are making, the pass a mate tells us of, and the
ball we have just received. The attacker (roles/passing_attacker.py) weighs a pass as it goes to the ball and at
the grab (pass_decision.py) and tells PassPlay; PassPlay then bends the auction's outcome for us and our mates,
through our role and our claim (the bids the mates hear), so that the auction stays consistent while the ball
travels:

- making a pass (from the decision to the kick, at most PREPARE_TIME s): we keep the attacker's role whatever the
  auction says, and tell the pass (our team message's pass_to, pass_x, pass_y: passing.py's target);
- after the kick, for PASS_TOLD s: we still tell it, bid YIELD m more for the attack (the mates stop counting us
  as the attacker), and play the supporter where the auction still gives us the attacker (we do not chase our own
  pass);
- told a pass (a mate's message names us, passing.py's telling; also right after our own pass's kick: a quick
  return pass ends our telling): we play the attacker, whatever role we had (the attacker receives first:
  receive_pass, then takes the ball on), claim it and bid 0 for the attack (the cheapest bid: the mates hand us
  the role with our next message, and the passer has yielded);
- after the ball is received, for TAKE_ON s: we keep the attacker's role and bid, while the bids catch up;
- penalised, or out of PLAYING (`stop`): no pass is made, told or heard.

The goalie (GOALIE_NUMBER) never passes nor receives. planner.toml's `passing = false` (`cerberus-player
--passing off`, the match's `cerberus-nopass` team) turns all of it off: roles and claims are the auction's.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.passing import PASS_HEARD, PASS_TOLD, PassChoice, telling
from player.planner.roles.auction import ATTACKER, GOALIE, GOALIE_NUMBER, SUPPORTER
from player.planner.team_view import Claim, MateState
from protocol.teammessage import NO_PASS

PREPARE_TIME = 15.0  # s from the decision (approaching the ball) to the kick at most: else abandoned
#: s: a mate's pass intent told longer than this since first heard is no pass (its making, its telling after the
#: kick, and its hearing at most): a forged or stuck intent that would keep us receiving (player/team.py refuses it)
INTENT_LIMIT = PREPARE_TIME + PASS_TOLD + PASS_HEARD
TAKE_ON = 4.0  # s after receiving the ball we keep the attacker's role and bid
YIELD = 10.0  # m added to the passer's attack bid after its kick


@dataclass
class OurPass:
    """The pass we are making: the choice, when it was decided (s), and when its kick was made (None: not yet)."""

    choice: PassChoice
    since: float
    kicked_at: float | None = None


@runtime_checkable
class PassAware(Protocol):
    """A role that passes and receives in games: the planner hands it the PassPlay each frame."""

    play: PassPlay | None


class PassPlay:
    """Our part in passes in a game; `update` each frame before the role, `role` and `claim` in PLAYING."""

    def __init__(self, params: PlannerParams) -> None:
        self.enabled = params.passing
        self.mates: tuple[MateState, ...] = ()
        self.now = 0.0  # s, this frame's time
        self.ours: OurPass | None = None
        self.heard: MateState | None = None  # the mate telling us a pass is coming, this frame
        self.received_at: float | None = None  # s, when we last received a pass
        self.passes = 0  # passes kicked (for the curious)
        self.received = 0  # passes received
        #: grabs by the pass weighed at them: pass_decision.py's verdict words (a fixed set of reasons: bounded)
        self.verdicts: Counter[str] = Counter()
        self.line_ups = 0  # approaches that lined up for a pass (apart from the grabs' verdicts: those count grabs)

    def update(self, inputs: PlannerInputs) -> None:
        """This frame's mates and time; a pass told out, or one not kicked in time, is over."""
        self.mates, self.now = inputs.mates, inputs.time
        ours = self.ours
        if ours is not None:
            over = ours.kicked_at is not None and self.now - ours.kicked_at > PASS_TOLD
            if over or (ours.kicked_at is None and self.now - ours.since > PREPARE_TIME):
                self.ours = None
        told = telling(inputs.mates, inputs.number) if self.enabled and inputs.number != GOALIE_NUMBER else None
        if told is not None and self.ours is not None and self.ours.kicked_at is not None:
            self.ours = None  # our pass is kicked and a mate passes to us: the quick return pass is ours to take
        self.heard = told if self.preparing is None else None  # making a pass ourselves, we are not the receiver

    def stop(self, claim: Claim | None) -> Claim | None:
        """Play stopped for us (penalised, or out of PLAYING): the pass we make or are told is over, and `claim` (the
        one our heartbeats keep telling) says no pass any more."""
        self.ours, self.heard = None, None
        if claim is None or claim.pass_to == NO_PASS:
            return claim
        return dataclasses.replace(claim, pass_to=NO_PASS, pass_x=0.0, pass_y=0.0)

    def attach(self, role: object) -> None:
        """Hand ourselves to a role that passes; any other role abandons a pass not yet kicked."""
        if isinstance(role, PassAware):
            role.play = self
        elif self.ours is not None and self.ours.kicked_at is None:
            self.ours = None

    # --- told by the attacker ------------------------------------------------------------------------------------

    def decided(self, choice: PassChoice) -> None:
        """The attacker chose to pass."""
        self.ours = OurPass(choice, self.now)

    def kicked(self) -> None:
        """The pass's kick was made."""
        if self.ours is not None:
            self.ours.kicked_at = self.now
            self.passes += 1

    def abandon(self) -> None:
        """The pass under way will not be kicked."""
        if self.ours is not None and self.ours.kicked_at is None:
            self.ours = None

    def took(self) -> None:
        """We received a pass: the ball lies at our feet."""
        self.received_at = self.now
        self.received += 1

    @property
    def preparing(self) -> PassChoice | None:
        """The pass being made, not yet kicked."""
        return self.ours.choice if self.ours is not None and self.ours.kicked_at is None else None

    @property
    def taking_on(self) -> bool:
        """Within TAKE_ON s of receiving a pass."""
        return self.received_at is not None and self.now - self.received_at <= TAKE_ON

    # --- the auction bent ------------------------------------------------------------------------------------

    def role(self, auctioned: str) -> str:
        """The role to play, given the auction's."""
        if not self.enabled or auctioned == GOALIE:
            return auctioned
        if self.ours is not None:
            if self.ours.kicked_at is None:
                return ATTACKER
            return SUPPORTER if auctioned == ATTACKER else auctioned
        if self.heard is not None or self.taking_on:
            return ATTACKER
        return auctioned

    def claim(self, claim: Claim, role: str) -> Claim:
        """Our claim for the mates: the role we play, the bids bent as the module says, the pass we tell."""
        if not self.enabled or role == GOALIE:
            return claim
        ours = self.ours
        if ours is not None:
            attack = claim.attack + YIELD if ours.kicked_at is not None else claim.attack
            x, y = ours.choice.target
            return dataclasses.replace(claim, role=role, attack=attack, pass_to=ours.choice.mate, pass_x=x, pass_y=y)
        if self.heard is not None or self.taking_on:
            return dataclasses.replace(claim, role=role, attack=0.0, pass_to=NO_PASS)
        return claim
