"""Answers the issue-15 parser's rules must read: polarity idioms, refusals without a "no",
partial agreement, hand-backs, questions, corrections, confidence and asking back.

These pin the rules, so they read with the rules and the act model filling their gaps, not
through the verifier, which may weigh the act model's reading above the rules' or ask back
(``tests/dialog/test_verifier.py``; the corpora measure the whole)."""

from __future__ import annotations

import pytest

from micobot.dialog.acts import HumanAct
from micobot.dialog.understanding import UNCLEAR_BELOW, OfflineParser
from micobot.helpfulness import BetaSentimentHelpfulness
from micobot.taskfile import load_task

# steps 7 and 8 of the car (0-based 6, 7): window, seats
CAR = OfflineParser(load_task("assemble_car"), verify=False)
POUR = OfflineParser(load_task("pour_package"), verify=False)


@pytest.mark.parametrize(
    ("text", "act"),
    [
        ("Definitely not.", HumanAct.REJECT),
        ("No problem at all, leave it with me.", HumanAct.ACCEPT),
        ("I don't mind at all.", HumanAct.ACCEPT),
        ("Forget it.", HumanAct.REJECT),
        ("I refuse.", HumanAct.REJECT),
        ("I'd love to, but I'm on a call.", HumanAct.REJECT),
        ("ok ill do it 👍", HumanAct.ACCEPT),
        ("nah", HumanAct.REJECT),
        ("No dramas.", HumanAct.ACCEPT),
        ("There's no reason I can't.", HumanAct.ACCEPT),
        ("That's way above my pay grade.", HumanAct.REJECT),
        ("Sorry love, I only just sat down.", HumanAct.REJECT),
        ("I ain't doin' that.", HumanAct.REJECT),
        ("Hmm, that might be a little tricky for me.", HumanAct.REJECT),
        ("No duh, obviously.", HumanAct.ACCEPT),
        ("Sure, right after I solve world hunger.", HumanAct.REJECT),
        ("no hmm actually yeah ok ill do them", HumanAct.ACCEPT),
        ("Windows, seats, the glamour of it all. Pass.", HumanAct.REJECT),
    ],
)
def test_polarity_without_the_usual_words(text: str, act: HumanAct):
    assert CAR.parse(text, pending=[6, 7], next_step=6).act is act


def test_a_hand_back_refuses_and_gives_the_steps_to_the_robot():
    parse = POUR.parse("No, you do it, I'm not touching that.", pending=[3], next_step=3)
    assert parse.act is HumanAct.REJECT
    assert parse.robot_steps == (3,)
    assert parse.human_steps == ()


def test_partial_agreement_is_not_widened_to_the_whole_request():
    parse = CAR.parse("Yes, but just the seats.", pending=[6, 7], next_step=6)
    assert parse.act is HumanAct.ACCEPT
    assert parse.human_steps == (7,)


@pytest.mark.parametrize(
    ("text", "agreed"),
    [
        # the refusal names its step through a pronoun, or names none at all
        ("Fine, I'll bring the bowl, but I'm not going to fetch it.", (0,)),
        ("I'll get the bowl. The other thing is not happening.", (0,)),
        # both clauses in one piece: the speaker's own, not negated, clause stands
        ("The bowl I get, the package I won't carry.", (0,)),
        ("Sure, I'll get the bowl, but don't expect the package from me.", (0,)),
    ],
)
def test_a_refusal_within_an_answer_refuses_only_its_own_part(text: str, agreed: tuple[int]):
    parse = POUR.parse(text, pending=[0, 1], next_step=0)
    assert (parse.act, parse.human_steps, parse.robot_steps) == (HumanAct.ACCEPT, agreed, ())


def test_a_condition_on_the_robot_inside_a_refusal_is_a_split():
    parse = POUR.parse("I'll cut it, but only if you bring the scissors.", pending=[2, 3])
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        (2,),
        (3,),
    )


@pytest.mark.parametrize(
    "text",
    [
        "The package is torn.",
        "The scissors seem to be jammed.",
        "The bowl's not on the counter, I checked.",
        "The package is still missing, no idea where it went.",
        "The bowl's got a crack in it.",
        "The package is too wet to go on, sorry.",
    ],
)
def test_how_a_thing_is_is_a_report_not_an_answer(text: str):
    parse = POUR.parse(text, pending=[1], next_step=1)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (HumanAct.INFORM, (), ())


def test_an_it_after_a_report_means_the_thing_reported():
    parse = POUR.parse("The package is in the kitchen, could you get it?", next_step=0)
    assert (parse.act, parse.robot_steps) == (HumanAct.REQUEST_ROBOT, (1,))


@pytest.mark.parametrize(
    ("text", "next_step", "robot"),
    [
        ("Could you hand me the whatsit?", 2, (2,)),  # the scissors are next
        ("Just grab me the yellow one.", 1, (1,)),  # the package
        ("Could you hand me the whatsit?", 3, ()),  # cutting is next: no fetch to guess
    ],
)
def test_a_fetch_of_a_thing_not_named_is_the_next_fetch(text, next_step, robot):
    parse = POUR.parse(text, next_step=next_step)
    assert parse.robot_steps == robot
    assert parse.act is (HumanAct.REQUEST_ROBOT if robot else HumanAct.OTHER)


def test_a_question_is_its_own_act():
    parse = CAR.parse("Which bit am I meant to use?", pending=[5], next_step=5)
    assert parse.act is HumanAct.QUESTION
    assert (parse.robot_steps, parse.human_steps) == ((), ())


def test_a_correction_is_read_by_its_later_clause():
    parse = CAR.parse("Sure, I'll... oh, no, I can't hold the drill.", pending=[6, 7], next_step=6)
    assert parse.act is HumanAct.REJECT


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # markers in a row: what was meant comes after the last of them
        ("Could you cut it? No, hang on, I mean pour it.", [], "request_robot", (4,), ()),
        ("You fetch it, no, never mind, I'll fetch the scissors.", [2], "accept", (), (2,)),
        # "X first": the thing that comes first, not an excuse
        ("Bring the package. No. The bowl first.", [], "request_robot", (0,), ()),
        # a thing put right after a comma, an unpunctuated "oh wait" and "nvm"
        ("I'll get the bowl, no, the package, I mean.", [0, 1], "accept", (), (1,)),
        ("no i cant oh wait yes i can cut it", [3], "accept", (), (3,)),
        ("can u get the bowl wait nvm ill get it", [], "volunteer", (), (0,)),
        # "only X" after a correction, with an excuse for the rest
        ("I'll get both. No, only the bowl, the package is too heavy.", [0, 1], "accept", (), (0,)),
        (
            "I'll do both. Well, no: only the bowl; the package I'll leave.",
            [0, 1],
            "accept",
            (),
            (0,),
        ),
        ("Naw, no the package. I'll no touch it.", [1], "reject", (), (1,)),
        # "not you, I ...": the speaker takes it; "go on, you ...", "why not you?": handed back
        ("No, not you, I'll cut it.", [3], "accept", (), (3,)),
        ("Go on, you cut it, you're right there.", [3], "reject", (3,), ()),
        ("Why not you? You bring the scissors.", [2], "reject", (2,), ()),
        # a yes taken back, with nothing after it that agrees again
        ("Okay. Oh no, wait, my back is killing me.", [3], "reject", (), (3,)),
        ("Fine. No, sorry, I'll do it anyway.", [3], "accept", (), (3,)),
        # "them" after a correction: the thing the words taken back named
        (
            "I'll grab the shears. Actually no, you grab them, I'll cut.",
            [],
            "propose_split",
            (2,),
            (3,),
        ),
        # "only X" beside the robot's part: the speaker's part
        ("Both? No, only the bowl, you bring the bag.", [0, 1], "propose_split", (1,), (0,)),
        ("just the bowl, the bag is yours", [0, 1], "propose_split", (1,), (0,)),
        # a "no" after an interjection takes back the question before it
        ("Could you cut it? Oh no, you can't. I'll cut it then.", [], "volunteer", (), (3,)),
        # "X too, why not": the correction adds to what it follows
        (
            "I'll get the bowl, and, ah, actually, the bag too, why not.",
            [0, 1],
            "accept",
            (),
            (0, 1),
        ),
    ],
)
def test_a_correction_is_read_by_what_was_meant(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "robot", "human"),
    [
        # "it" after a thing handed to the robot: that thing's next step, by its verb
        ("Fetch the package and I'll cut it open.", (1,), (3,)),
        ("You get the package, I'll pour it.", (1,), (4,)),
        ("Grab the scissors, then I'll cut it.", (2,), (3,)),
    ],
)
def test_it_after_the_robots_part_is_the_things_next_step(text, robot, human):
    parse = POUR.parse(text, next_step=0)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        robot,
        human,
    )


@pytest.mark.parametrize(
    "text",
    [
        "You needn't bother with the package, I'll get it.",
        "No need for you to fetch the package, I will do it.",
    ],
)
def test_no_need_for_the_robot_is_no_request(text: str):
    parse = POUR.parse(text, next_step=1)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (HumanAct.VOLUNTEER, (), (1,))


@pytest.mark.parametrize(
    ("text", "human"),
    [
        ("Okay, I'll get the package.", (1,)),  # one thing of two named: that one
        ("Okay, I'll get the bowl and the package.", (0, 1)),
        ("Okay, I'll get them.", (0, 1)),  # a word that takes in the whole request
    ],
)
def test_an_answer_that_names_part_of_the_request_takes_on_that_part(text, human):
    parse = POUR.parse(text, pending=[0, 1], next_step=0)
    assert (parse.act, parse.human_steps) == (HumanAct.ACCEPT, human)


@pytest.mark.parametrize(
    ("text", "act", "robot", "human"),
    [
        # a list of places, and a bare answer after a comma, belong to the pick before it
        ("First and last, yes. The middle one, no.", "accept", (), (0, 2)),
        ("The second and third, sure; the first, you.", "propose_split", (0,), (1, 2)),
        ("The first one, no.", "reject", (), (0,)),
    ],
)
def test_picks_by_place_keep_their_own_answer(text, act, robot, human):
    parse = POUR.parse(text, pending=[0, 1, 2], next_step=0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "act", "human"),
    [
        # a gerund with a doubled consonant is the verb it is ("putting it", "cutting it")
        ("Don't touch the bag, I'm getting it myself.", "volunteer", (1,)),
        # "I am not ...ing" commits no one
        ("I'm not fetching the scissors. That's your job.", None, ()),
        ("I'm not bringing the bowl over.", None, ()),
    ],
)
def test_gerunds_and_i_am_not(text, act, human):
    parse = POUR.parse(text, next_step=0)
    if act is not None:
        assert parse.act.value == act
    assert parse.human_steps == human


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # what the robot can do, asked: a question, not a request
        ("Can you actually cut a package?", [], "question", (), ()),
        ("Are you even able to pour?", [], "question", (), ()),
        ("can you carry the bowl or not", [], "question", (), ()),
        ("Can you carry the bowl?", [], "request_robot", (0,), ()),
        # whether the robot can, asked back: a question, not a hand-back; with a reason, one
        ("Can't you cut it?", [3], "question", (), ()),
        ("couldnt you do that one", [3], "question", (), ()),
        ("Would you not manage it yourself?", [3], "question", (), ()),
        ("Can't you do it yourself, I'm busy.", [3], "reject", (3,), ()),
        ("I cant you do it", [3], "reject", (3,), ()),
        # "not only", "&", a bare "ye"
        ("Not only the bowl, the bag too.", [0, 1], "accept", (), (0, 1)),
        ("bowl & bag yes", [0, 1, 2], "accept", (), (0, 1)),
        ("ye", [4], "accept", (), (4,)),
        # one letter typed: "y", "n"
        ("y", [4], "accept", (), (4,)),
        ("n.", [4], "reject", (), (4,)),
        # whether the robot can, asked with "or no?" or "or is that beyond you?"
        ("Could you pour it, or is that beyond you?", [], "question", (), ()),
        ("The cutting, you could do it, or no?", [], "question", (), ()),
        # which of two ways, with a comma before the "or"
        ("Should I cut it now, or is that for later?", [], "question", (), ()),
        # refusals without a no: unavailable, eventually
        ("Let's just say I'm unavailable.", [2], "reject", (), (2,)),
        ("I'll get to the scissors eventually.", [2], "reject", (), (2,)),
        # an interjection before an order, "them" for "the"
        ("oi fetch them scissors", [], "request_robot", (2,), ()),
        # a thing in its place is a report
        ("Bowl's on.", [], "inform", (), ()),
        # "the rest can wait": the rest is not taken on
        ("I'll get the bowl, the rest can wait.", [0, 1, 2], "accept", (), (0,)),
    ],
)
def test_questions_orders_reports_and_deferrals(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


def test_a_fault_beside_a_cant_is_a_report_not_a_refusal():
    parse = POUR.parse("The scissors are jammed, I can't get them open.", pending=[3])
    assert parse.act is HumanAct.INFORM


@pytest.mark.parametrize(
    ("text", "act", "human"),
    [
        ("Yes, I can fetch the bowl and the package for you.", "accept", (0, 1)),
        ("The second. Not the first.", "accept", (1,)),
        ("Not the first one. The second, fine.", "accept", (1,)),
    ],
)
def test_for_you_and_picks_with_a_not(text, act, human):
    parse = POUR.parse(text, pending=[0, 1], next_step=0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, (), human)


@pytest.mark.parametrize(
    ("text", "pending", "robot", "human"),
    [
        ("I'll get the bowl; the package is on you.", [0, 1], (1,), (0,)),
        ("The fetching's on you, the cutting's on me.", [], (0, 1, 2), (3,)),
        # "it" of a two-step request, the other side naming one: the other step
        ("I'll cut it if you go get it.", [2, 3], (2,), (3,)),
        # a proposal put as a question, and an "it" with a place after it
        ("Shall we say I get the bowl and you get the package?", [], (1,), (0,)),
        ("I open the package and you, you pour it in the bowl.", [], (4,), (2, 3)),
    ],
)
def test_on_you_and_on_me_divide_the_work(text, pending, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=0)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        robot,
        human,
    )


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # as a speech recogniser writes it: no punctuation, no capitals
        ("bowl yes package no", [0, 1], "accept", (), (0,)),
        ("i will get the package not the bowl", [0, 1], "accept", (), (1,)),
        ("could you get the bowl no wait i will get it", [], "volunteer", (), (0,)),
        ("yes i will cut it actually no i cant", [3], "reject", (), (3,)),
        # Scots and Irish English
        ("Aye, I'll fetch the bowl, but I cannae carry the package.", [0, 1], "accept", (), (0,)),
        ("I'm no cutting that.", [3], "reject", (), (3,)),
        ("I'm only after sitting down.", [3], "reject", (), (3,)),
        # a yes in a moment, manners that are no consent
        ("Alright. Give me a sec.", [3], "accept", (), (3,)),
        ("I'll leave that to you, if you don't mind.", [3], "reject", (3,), ()),
        ("fiiine", [3], "accept", (), (3,)),
        # "just X" with an excuse: the excuse is for the rest
        ("Just the bowl, my back is killing me.", [0, 1], "accept", (), (0,)),
        ("The package is wrapped up, lovely job.", [], "inform", (), ()),
        # a hedge turns its part down: "for the package, I'm not so sure"
        ("I can bring the bowl. The package, I'm not so sure.", [0, 1], "accept", (), (0,)),
        ("The bowl I'll get; the package, I'm afraid, I must leave.", [0, 1], "accept", (), (0,)),
        # a thing asked for with a "please", after thanks; "find that X"
        ("Thanks for the bowl, and the package now, please.", [], "request_robot", (1,), ()),
        ("Lovely, and could you find that package?", [], "request_robot", (1,), ()),
        # reports: a step named done; the robot's slip told in the present tense
        ("Cutting done!", [], "inform", (), ()),
        ("Right, the cutting job is complete.", [3], "inform", (), ()),  # "complete" and its "."
        ("You spill the package, look.", [], "inform", (), ()),
        ("Consider it done.", [3], "accept", (), (3,)),
        ("gonna cut the package open now", [], "volunteer", (), (2, 3)),  # as "I'll ..."
        ("The bowl doesn't seem to be on the counter.", [0], "inform", (), ()),
        # Nigerian English; a choice asked; a preference for the robot hands back
        ("No wahala, I go do am.", [3], "accept", (), (3,)),
        ("I no fit cut am.", [3], "reject", (), (3,)),
        ("Bowl now or after the package?", [0], "question", (), ()),
        ("I'd prefer that you cut it.", [3], "reject", (3,), ()),
        ("Bowl on me, package on you.", [], "propose_split", (1,), (0,)),
        # a double negation is a yes; "I never said I wouldn't" takes nothing back
        ("I'm not unwilling to cut it.", [3], "accept", (), (3,)),
        ("I never said I wouldn't.", [3], "accept", (), (3,)),
        # a yes idiom in a piece is no negation; "are no trouble" is one piece
        ("i dont mind cutting but i wont pour", [3, 4], "accept", (), (3,)),
        ("I won't fetch the bowl, though the package is no trouble.", [0, 1], "accept", (), (1,)),
        ("can do the cutting, cant pour tho", [3, 4], "accept", (), (3,)),
        (
            "i will get the bowl and the package the scissors are too far",
            [0, 1, 2],
            "accept",
            (),
            (0, 1),
        ),
    ],
)
def test_speech_dialects_and_manners(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


def test_conflicting_cues_ask_back_instead_of_committing():
    parse = CAR.parse("Sure, I'm busy.", pending=[6, 7], next_step=6)
    assert parse.act is HumanAct.UNCLEAR
    assert parse.confidence < UNCLEAR_BELOW
    sure = CAR.parse("Sure, I'll do it.", pending=[6, 7], next_step=6)
    assert sure.act is HumanAct.ACCEPT
    assert sure.confidence >= UNCLEAR_BELOW


def test_not_what_i_said_takes_back():
    parse = POUR.parse("No, that's not what I said.", pending=[3], next_step=3)
    assert parse.retracts
    assert parse.act is HumanAct.REJECT


def test_five_sarcastic_refusals_bring_p_h_below_a_third():
    estimator = BetaSentimentHelpfulness()
    for line in (
        "Oh great, another chore. No.",
        "Wonderful idea, truly. Not happening.",
        "Sure, right after I win the lottery. No way.",
        "Lovely. Forget it.",
        "What a fantastic plan. I refuse.",
    ):
        parse = POUR.parse(line, pending=[3], next_step=3)
        assert parse.act is HumanAct.REJECT, line
        estimator.observe(parse.act, parse.sentiment, answered_request=True, text=line)
    assert estimator.p_help < 0.3


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # a refusal that names one thing of the request refuses that thing alone
        ("The bag's too heavy for me, I won't lift it.", [0, 1], "reject", (), (1,)),
        ("cant do the shears, my hands shake", [2, 3], "reject", (), (2,)),
        # but not one that takes in the whole request
        ("No, I'm not doing the bowl or the bag.", [0, 1], "reject", (), (0, 1)),
        # a refusal denied is no answer; what follows it is
        ("It's not as if I can't cut. Fine, I'll cut it.", [3], "accept", (), (3,)),
        ("Not that I don't want to. I just can't right now.", [3], "reject", (), (3,)),
        # a yes put off, or to a day that never comes
        ("Sure, later.", [4], "reject", (), (4,)),
        ("yeah when pigs fly", [4], "reject", (), (4,)),
        ("Oh yes, I'd adore pouring it. Not.", [4], "reject", (), (4,)),
        ("No chance... just kidding, I'll pour it.", [4], "accept", (), (4,)),
        # asking whether one must is a question, not a refusal
        ("Do I have to?", [4], "question", (), ()),
        # "yeah nah" says no, "ja, no" yes; dialect words written out
        ("yeah nah, not the bowl", [0], "reject", (), (0,)),
        ("Ja, no, fine, I'll grab the bowl.", [0], "accept", (), (0,)),
        ("Yuh bring di scissors, mi wi cut it.", [2, 3], "propose_split", (2,), (3,)),
        ("Don't tha bother, I'll fetch t'bowl mesen.", [], "volunteer", (), (0,)),
        ("I get the bowl, just that one.", [0, 1], "accept", (), (0,)),
    ],
)
def test_partial_refusals_denied_refusals_put_off_yeses_and_dialects(
    text, pending, act, robot, human
):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # a thing and whose it is
        ("bowl me, bag you", [0, 1], "propose_split", (1,), (0,)),
        ("The bowl I take, the bag is for you.", [0, 1], "propose_split", (1,), (0,)),
        (
            "I'll do the bowl; the bag and the shears are yours.",
            [0, 1, 2],
            "propose_split",
            (1, 2),
            (0,),
        ),
        # but "for you" beside what the speaker does is no one's part
        ("I can bring the bowl and the bag for you.", [0, 1], "accept", (), (0, 1)),
        # questions behind an apology, "yet?", a question left hanging on "or"
        ("I'm sorry, which bowl do you mean?", [0], "question", (), ()),
        ("Sorry to bother you, but could you remind me what's next?", [], "question", (), ()),
        ("Poured yet?", [], "question", (), ()),
        ("so should i pour all of it or", [4], "question", (), ()),
        # how the robot's attempt went, with adverbs, and a thing not where it was said to be
        ("You literally just dropped the bag.", [], "inform", (), ()),
        ("Scissors aren't where you said.", [], "inform", (), ()),
        # the subject left out
        ("Can grab the bowl, but I'm not carrying the bag.", [0, 1], "accept", (), (0,)),
    ],
)
def test_whose_it_is_apologetic_questions_reports_and_a_subject_left_out(
    text, pending, act, robot, human
):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


def test_the_rest_is_yours_with_no_the():
    parse = POUR.parse("I cut. Rest's yours.", next_step=3)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        (4,),
        (3,),
    )


def test_put_on_fits_a_thing_rather_than_bringing_it():
    parse = CAR.parse("You bring the tray and the wheels, and I'll put the wheels on.")
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        (0, 1),
        (3,),
    )
    assert CAR.parse("Put the wheels on the table.").robot_steps == (1,)


def test_words_that_answer_a_request_with_nothing_readable_are_asked_back():
    """To a pending request, a line the rules cannot place is ``unclear`` with the steps
    asked, so the robot checks instead of taking it for no answer."""
    got = POUR.parse("Hrmph.", pending=[0], next_step=0)
    assert (got.act, got.human_steps) == (HumanAct.UNCLEAR, (0,))
    assert got.confidence < UNCLEAR_BELOW
    # with nothing asked, it is just a remark
    assert POUR.parse("Hrmph.").act is HumanAct.OTHER
    # questions that challenge the robot stay questions
    assert POUR.parse("Wait, you can't even cut it?", pending=[3], next_step=3).act is (
        HumanAct.QUESTION
    )


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # the step asked for instead, of the robot
        ("I'd love to, but my back hurts. Would you mind getting it?", [0], "reject", (0,), ()),
        ("I'd like you to fetch the shears yourself.", [2], "reject", (2,), ()),
        ("It makes more sense for you to bring the bowl.", [0], "reject", (0,), ()),
        ("Bowl? Sure. Wait, no, that's all you.", [0], "reject", (0,), ()),
        ("I'll leave that one to you.", [0], "reject", (0,), ()),
        # refusals without a "no", in standard English
        ("I'm not comfortable handling scissors.", [2], "reject", (), (2,)),
        ("Could we maybe wait on the bowl?", [0], "reject", (), (0,)),
        ("I'm not your pouring person.", [4], "reject", (), (4,)),
        ("maybe l8r", [4], "reject", (), (4,)),
        # a claim about the robot denied, and a joke taken back
        ("It's not like you can cut it. I'll do it.", [3], "accept", (), (3,)),
        ("I refuse. Kidding. I'll pour it.", [4], "accept", (), (4,)),
        # at it, as asked
        ("Pouring. Stand back.", [4], "accept", (), (4,)),
        # a thing and "please" asks the robot; a hedge turns its part down
        ("bag please, then the bowl's mine", [0, 1], "propose_split", (1,), (0,)),
        ("I'll get the bowl. The bag is another matter.", [0, 1], "accept", (), (0,)),
        ("I'll get the bowl. The bag I'm less sure about.", [0, 1], "accept", (), (0,)),
        # reports of how a thing is
        ("Scissors are dead blunt, the bag's now open though.", [], "inform", (), ()),
        ("Cut. That was harder than it looked.", [], "inform", (), ()),
    ],
)
def test_hand_backs_refusals_denials_and_reports_in_standard_english(
    text, pending, act, robot, human
):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # a yes that hands the step straight back is no yes
        ("Sure, sure. Pour it yourself.", [4], "reject", (4,), ()),
        ("Yeah, when pigs fly. Your turn.", [4], "reject", (4,), ()),
        ("I don't have time for this. Handle it.", [4], "reject", (4,), ()),
        ("Not right now, you fetch the bowl.", [0], "reject", (0,), ()),
        ("You.", [0], "reject", (0,), ()),
        # yeses behind a "no"
        ("No cap, I'll pour it.", [4], "accept", (), (4,)),
        ("No, no, it's fine, I'll pour it.", [4], "accept", (), (4,)),
        ("Well, it won't pour itself. Fine.", [4], "accept", (), (4,)),
        # an apology before an excuse is no correction
        ("No, sorry, I'm hopeless at pouring.", [4], "reject", (), (4,)),
        ("Sorry, I'm a bit tied up at the moment.", [4], "reject", (), (4,)),
        ("I'll have to pass on the pouring, sorry about that.", [4], "reject", (), (4,)),
        # "only if you ... will I ..."
        ("Only if you bring the shears will I cut it.", [], "propose_split", (2,), (3,)),
        # "I've got it" takes it on
        ("Don't worry about the bowl, I've got it.", [], "volunteer", (), (0,)),
        # what happened to a thing
        ("The bag ripped.", [], "inform", (), ()),
        ("The bowl's about to fall off the table.", [], "inform", (), ()),
        ("No scissors left in the drawer.", [], "inform", (), ()),
    ],
)
def test_hand_backs_after_a_yes_apologies_and_what_happened(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        ("No, it's fine, I'll pour it.", [4], "accept", (), (4,)),
        ("no prob ill pour it", [4], "accept", (), (4,)),
        ("Thank you, but no. The bowl stays where it is.", [0], "reject", (), (0,)),
        ("Better not, I'd only spill it.", [4], "reject", (), (4,)),
        ("Oh sure, I'll sprint over there. Not tonight.", [0], "reject", (), (0,)),
        ("Let's leave the bowl for later, I'm knackered.", [0], "reject", (), (0,)),
        # questions
        ("Can you even hold scissors at all?", [], "question", (), ()),
        ("Could you open a bag if I showed you how?", [], "question", (), ()),
        ("Do we really need the bowl?", [], "question", (), ()),
        ("Can it wait till I'm off the phone?", [4], "question", (), ()),
        ("Should I cut along the top or the side?", [3], "question", (), ()),
        # where a thing is not
        ("I can't find the shears anywhere.", [2], "inform", (), ()),
        ("All poured, nothing spilled!", [], "inform", (), ()),
    ],
)
def test_more_standard_english_yeses_noes_questions_and_reports(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        # a question, then a remark that commits no one
        ("Which bowl? There are two on the counter.", [], "question", (), ()),
        ("The bag goes in after the bowl, right?", [], "question", (), ()),
        # "a bit" as "somewhat" names no bit
        ("Sorry, I'm a bit tied up at the moment.", [4], "reject", (), (4,)),
        # a bare "I will." after a correction, and hand-backs at the end of a line
        ("You do it. Wait, I will.", [4], "accept", (), (4,)),
        ("I can't quite reach the bag, would you mind?", [1], "reject", (1,), ()),
        ("I'd love to, but no, I'll leave the pouring to you!", [4], "reject", (4,), ()),
        ("No scissors left.", [2], "inform", (), ()),
        # things named, one turned down; a thing in its place, said without a verb
        ("Bowl. Not the bag.", [0, 1], "accept", (), (0,)),
        ("Bowl on.", [], "inform", (), ()),
    ],
)
def test_questions_before_remarks_a_bit_and_hand_backs_at_the_end(text, pending, act, robot, human):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


def test_a_bit_that_is_the_drill_bit_is_still_named():
    assert CAR.parse("Could you bring the bit?").robot_steps == (4,)
    assert CAR.parse("The bit is a bit stuck.").act is HumanAct.INFORM


@pytest.mark.parametrize(
    ("text", "pending", "act", "robot", "human"),
    [
        ("yo robot bring me the bowl pls", [], "request_robot", (0,), ()),
        ("Cutting? Nope, that's a robot job.", [3], "reject", (3,), ()),
        ("I couldn't possibly say no to you, I'll cut it.", [3], "accept", (), (3,)),
        ("Sure, I'll pour it, said no one ever.", [4], "reject", (), (4,)),
        ("Pouring is my life's calling. Try again.", [4], "reject", (), (4,)),
        ("I shall pass, thank you.", [4], "reject", (), (4,)),
        ("I'm not the best person for scissors.", [2], "reject", (), (2,)),
        ("I've never done this, is it a cut or a tear?", [3], "question", (), ()),
        ("My son already brought the bowl, sorry, he couldn't wait.", [0], "inform", (), ()),
        ("I put the bowl out before you even asked.", [0], "inform", (), ()),
        ("The bag sort of got squashed, sorry.", [1], "inform", (), ()),
        # a refusal of "it" after a part taken on refuses the step its verb names
        ("I'll happily cut it open, but I won't go looking for them.", [2, 3], "accept", (), (3,)),
        ("Yeah, I'm gonna pass on that one.", [4], "reject", (), (4,)),
        ("No, it's okay, it's fine, I'll pour it.", [4], "accept", (), (4,)),
        ("Oh, sure, I'll... actually, could you? Sorry.", [4], "reject", (4,), ()),
        ("I'm not pouring it, you're perfectly capable.", [4], "reject", (4,), ()),
        ("ya both", [0, 1], "accept", (), (0, 1)),
        ("The bag's all crumpled, by the way.", [], "inform", (), ()),
        ("Bowl only, I've got to go.", [0, 1], "accept", (), (0,)),
        # a correction that adds to what it follows
        ("I'll get just the bowl. No, go on, I'll get the bag too.", [0, 1], "accept", (), (0, 1)),
        ("Not the bag, my hands are all sticky.", [0, 1], "reject", (), (1,)),
    ],
)
def test_addressing_the_robot_jobs_and_irony_and_reports_with_excuses(
    text, pending, act, robot, human
):
    parse = POUR.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("text", "robot", "human"),
    [
        # a thing joined by "and" to the robot's list is the robot's
        ("You fetch the bowl and the bag, I'll cut.", (0, 1), (3,)),
        ("Bring me the bowl and the bag and I'll open it.", (0, 1), (3,)),
        # but a thing named alone before a clause that has none is that clause's object
        ("The bowl and the bag I'll get, the scissors you bring.", (2,), (0, 1)),
    ],
)
def test_lists_and_things_named_first(text, robot, human):
    parse = POUR.parse(text)
    assert (parse.act, parse.robot_steps, parse.human_steps) == (
        HumanAct.PROPOSE_SPLIT,
        robot,
        human,
    )


@pytest.mark.parametrize(
    ("parser", "text", "pending", "act", "robot", "human"),
    [
        # a carer or therapist speaking for the person they came with: the human side
        (POUR, "He'll open the bag; can you bring the scissors?", [], "propose_split", (2,), (3,)),
        (CAR, "You get the drill and she'll fit the wheels.", [], "propose_split", (2,), (3,)),
        (POUR, "Pass him the bowl, please; he won't be walking today.", [0], "reject", (0,), ()),
        # a no denied, or asked back and answered
        (POUR, "I'm not saying no. I'll cut it.", [3], "accept", (), (3,)),
        (POUR, "Refuse? Never. I'll fetch the scissors.", [2], "accept", (), (2,)),
        (POUR, "Would I mind? Goodness, no. I'll cut it open.", [3], "accept", (), (3,)),
        (
            CAR,
            "I wouldn't dream of making you carry the tray. I'll bring it.",
            [0],
            "accept",
            (),
            (0,),
        ),
        # a yes nobody means
        (
            POUR,
            "Right, I'll just wander off and find the scissors for you, shall I?",
            [2],
            "reject",
            (),
            (2,),
        ),
        (POUR, "yeah let me just carry the bag with one arm, great idea", [1], "reject", (), (1,)),
        # refusals without a no, and hand-backs
        (POUR, "Bowl? I'm flat out.", [0], "reject", (), (0,)),
        (POUR, "I'll bring the bowl. On second thoughts, you bring it.", [0], "reject", (0,), ()),
        (POUR, "Nope, fetch it yerself.", [2], "reject", (2,), ()),
        (POUR, "My hands are shaking too much. You'll have to do it.", [2], "reject", (2,), ()),
        # what the robot did, and "both" of a request
        (POUR, "You've knocked the bag off the table.", [], "inform", (), ()),
        (POUR, "You bring both and I'll do the cutting.", [0, 1], "propose_split", (0, 1), (3,)),
        # a correction said twice puts right what came before the first
        (POUR, "Get the bag. Wait, the bowl, I mean the bowl.", [], "request_robot", (0,), ()),
    ],
)
def test_carers_denied_noes_sarcastic_yeses_and_corrections_said_twice(
    parser, text, pending, act, robot, human
):
    parse = parser.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


GIFT = OfflineParser(load_task("pack_gift_box"), verify=False)


@pytest.mark.parametrize(
    ("parser", "text", "pending", "act", "robot", "human"),
    [
        # markers in a row put right what came before the first of them
        (
            POUR,
            "Can you get the scissors? No, sorry, I meant the bag.",
            [],
            "request_robot",
            (1,),
            (),
        ),
        (
            POUR,
            "Bring me the bag... oh, what am I saying, the bowl, I mean the bowl.",
            [],
            "request_robot",
            (0,),
            (),
        ),
        (
            POUR,
            "Bring the scissors, my mistake, the bag. Bring the bag.",
            [],
            "request_robot",
            (1,),
            (),
        ),
        (CAR, "I'll do both. No, on second thought, only the seats.", [6, 7], "accept", (), (7,)),
        (
            POUR,
            "I'll do both, actually just the bowl, I'm not sure I can lift the bag.",
            [0, 1],
            "accept",
            (),
            (0,),
        ),
        # "just the X" opens an answer: the rest of it is a remark or an excuse
        (CAR, "Just the seats, the window looks tricky.", [6, 7], "accept", (), (7,)),
        (GIFT, "Only the lid, the ribbons are a faff.", [3, 4], "accept", (), (3,)),
        (
            CAR,
            "Just the window, I reckon. Oh, fine, the seats as well.",
            [6, 7],
            "accept",
            (),
            (6, 7),
        ),
        # refusals and yeses in other words
        (CAR, "The drill I'm declining.", [2], "reject", (), (2,)),
        (POUR, "Pouring's a no from me.", [4], "reject", (), (4,)),
        (GIFT, "You're having a laugh, mate.", [6], "reject", (), (6,)),
        (POUR, "Couldn't be easier.", [0], "accept", (), (0,)),
        (CAR, "I'm not against fetching the tray.", [0], "accept", (), (0,)),
        (GIFT, "Off I go to the console, then.", [4], "accept", (), (4,)),
        # hand-backs, and a verb of cutting
        (POUR, "That one is yours, I'm afraid.", [2], "reject", (2,), ()),
        (GIFT, "I'm no good with tape, could you, um...?", [6], "reject", (6,), ()),
        (
            POUR,
            "You fetch the bowl and the bag, and I'll do the snipping.",
            [],
            "propose_split",
            (0, 1),
            (3,),
        ),
        # hand-backs, refusals and whose a thing is, in a recogniser's words
        (CAR, "honestly that's a you problem", [2], "reject", (2,), ()),
        (GIFT, "Taping is beyond what I'm prepared to do.", [6], "reject", (), (6,)),
        (
            POUR,
            "i will fetch the bag no excuse me i will fetch the bowl",
            [],
            "volunteer",
            (),
            (0,),
        ),
        (GIFT, "The lid's me if you fetch the ribbons.", [3, 4], "propose_split", (4,), (3,)),
        (
            POUR,
            "I'll get the scissors — strike that — the bag. Let me get the bag.",
            [],
            "volunteer",
            (),
            (1,),
        ),
        (CAR, "Not that I'm keen, but I won't refuse.", [1], "accept", (), (1,)),
        (POUR, "Wouldn't miss it for the world.", [0], "accept", (), (0,)),
        (CAR, "I'd be daft not to, it's right here.", [2], "accept", (), (2,)),
        (CAR, "I'm not averse to the seats.", [7], "accept", (), (7,)),
        (CAR, "The fetching I'm leaving with you.", [4], "reject", (4,), ()),
    ],
)
def test_corrections_in_a_row_narrowed_answers_and_more_refusals_and_yeses(
    parser, text, pending, act, robot, human
):
    parse = parser.parse(text, pending=pending, next_step=pending[0] if pending else 0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


@pytest.mark.parametrize(
    ("parser", "text", "pending", "next_step", "act", "robot", "human"),
    [
        # every pending step but the ones named after "but" / "except"
        (CAR, "All but the seats.", [5, 6, 7], 5, "accept", (), (5, 6)),
        (CAR, "Everything apart from the window, I reckon.", [5, 6, 7], 5, "accept", (), (5, 7)),
        (
            POUR,
            "I'll fetch everything except the bag, it weighs a ton.",
            [0, 1, 2],
            0,
            "accept",
            (),
            (0, 2),
        ),
        (GIFT, "All but the lid, that one's yours.", [1, 2, 3], 1, "propose_split", (3,), (1, 2)),
        # the work by its "-ing" noun, and a side said after a comma, a full stop or a "?"
        (GIFT, "Tying me, ribbons you.", [4, 5], 4, "propose_split", (4,), (5,)),
        (POUR, "Bowl? Mine. Bag? Yours.", [0, 1], 0, "propose_split", (1,), (0,)),
        (GIFT, "Ribbons, you. Wrapping, me.", [4, 5], 4, "propose_split", (4,), (5,)),
        # the robot told to keep off what the speaker then takes on
        (CAR, "Don't bother with the tray, I'll get it.", [], 0, "volunteer", (), (0,)),
        (POUR, "No need to fetch the scissors. I'll go.", [], 2, "volunteer", (), (2,)),
        (GIFT, "I'd rather you didn't fold it. Leave it to me.", [0], 0, "accept", (), (0,)),
        (CAR, "Don't touch the window. Mine.", [], 6, "volunteer", (), (6,)),
        # the robot's thing is not the robot doing it
        (
            POUR,
            "Oh yes, I'll drop everything and cut your parcel open. No.",
            [3],
            3,
            "reject",
            (),
            (3,),
        ),
        # a yes put off to another time
        (CAR, "I'll do it tomorrow.", [6], 6, "reject", (), (6,)),
        (GIFT, "Fine, I can get them in a bit.", [4], 4, "reject", (), (4,)),
        # a thing with a "not" after it, and "skipping"
        (GIFT, "The lid I'll do, the bow not.", [3, 7], 3, "accept", (), (3,)),
        (CAR, "Window's fine. The seats I'm skipping.", [6, 7], 6, "accept", (), (6,)),
        # the request echoed as a question is not an order
        (POUR, "Pour it? With my wrist? Oh, lovely. No.", [4], 4, "reject", (), (4,)),
        # a fetch verb with its doer names the one fetch asked (but "give me a minute" none)
        (GIFT, "I'll tie them. You fetch.", [4, 5], 4, "propose_split", (4,), (5,)),
        (GIFT, "You get them, I'll wrap.", [4, 5], 4, "propose_split", (4,), (5,)),
        (CAR, "Give me a minute.", [4], 4, "reject", (), (4,)),
        # the speaker's next "I will" after a no is its own answer
        (POUR, "I won't carry the bag, I'll bring the bowl though.", [0, 1], 0, "accept", (), (0,)),
        (CAR, "I'm gonna have to say no to that.", [2], 2, "reject", (), (2,)),
        (GIFT, "The lid? I'm your guy.", [3], 3, "accept", (), (3,)),
        # "you'll have to wait" puts off; it does not hand the step back
        (GIFT, "I'm on a call, you'll have to wait.", [4], 4, "reject", (), (4,)),
        # round 10: "that one I leave to you", "nor", "you want me to"
        (POUR, "That one I'll leave to you, I'm afraid.", [2], 2, "reject", (2,), ()),
        (CAR, "I won't carry the wheels, nor fetch the drill.", [1, 2], 1, "reject", (), (1, 2)),
        (
            GIFT,
            "You want me to fold it as well? Go on then, I'll fold it and do the paper.",
            [0, 1],
            0,
            "accept",
            (),
            (0, 1),
        ),
    ],
)
def test_all_but_sides_said_apart_keeping_off_deferrals_and_echoes(
    parser, text, pending, next_step, act, robot, human
):
    parse = parser.parse(text, pending=pending, next_step=next_step)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


_RULES = {
    task: OfflineParser(load_task(task), acts=False)
    for task in ("assemble_car", "pour_package", "pack_gift_box")
}


@pytest.mark.parametrize(
    ("task", "text", "pending", "next_step", "act", "robot", "human"),
    [
        # round 11: "the other two" are the steps asked that the line does not name
        (
            "pour_package",
            "I'll fetch the scissors. You get the other two.",
            [0, 1, 2],
            0,
            "propose_split",
            (0, 1),
            (2,),
        ),
        (
            "assemble_car",
            "You grab the bit, I'll do the other one.",
            [4, 5],
            4,
            "propose_split",
            (4,),
            (5,),
        ),
        # an order with a tag is not a question; "you ... or I ...?" is
        (
            "assemble_car",
            "Hand me that bit off the side table, yeah?",
            [],
            4,
            "request_robot",
            (4,),
            (),
        ),
        ("pack_gift_box", "Bring me the ribbons, right?", [], 4, "request_robot", (4,), ()),
        ("pour_package", "You cut it or I cut it?", [], 3, "question", (), ()),
        # the ask said back, then refused in the same words
        ("pack_gift_box", "Lid? I don't do lids.", [3], 3, "reject", (), (3,)),
        ("assemble_car", "Seats? I don't do seats.", [7], 7, "reject", (), (7,)),
        # "won't be any bother" is a yes
        ("pour_package", "That won't be any bother at all.", [0], 0, "accept", (), (0,)),
        ("pour_package", "I shouldn't think it'll be a problem.", [1], 1, "accept", (), (1,)),
        # "your part" hands the step back; "that's my job" takes it on
        ("assemble_car", "No. The window is your part.", [6], 6, "reject", (6,), ()),
        ("pack_gift_box", "Don't fold the flap. That's my job.", [], 0, "volunteer", (), (0,)),
        # "I done the seats": a report
        ("assemble_car", "I done the seats, mate.", [], 7, "inform", (), ()),
        # a "No, thank you." after sarcasm is the answer, not a correction
        (
            "assemble_car",
            "Oh brilliant, I do all the work while you watch. No, thank you.",
            [1, 2],
            1,
            "reject",
            (),
            (1, 2),
        ),
        # "I take it back" corrects what came before
        (
            "pour_package",
            "I won't pour. Hmm, I take it back. I'll pour it.",
            [4],
            4,
            "accept",
            (),
            (4,),
        ),
        # "..., I'll put them on the car": the fetched things' next step
        (
            "assemble_car",
            "You fetch the wheels and the drill and I'll put them on the car.",
            [],
            1,
            "propose_split",
            (1, 2),
            (3,),
        ),
        # round 11, second part: a step handed back in two words; a carer speaking for
        # the person ("let her", "herself", "she's doing"); yeses and noes said sideways
        ("pack_gift_box", "Your part.", [3], 3, "reject", (3,), ()),
        ("pour_package", "Not you, let her pour it herself.", [4], 4, "accept", (), (4,)),
        (
            "assemble_car",
            "No reason she can't fetch the drill. Let her get it.",
            [2],
            2,
            "accept",
            (),
            (2,),
        ),
        ("assemble_car", "shes doin the seats, not the window", [6, 7], 6, "accept", (), (7,)),
        (
            "pour_package",
            "I'm not saying I won't cut it, just give me a minute.",
            [3],
            3,
            "accept",
            (),
            (3,),
        ),
        ("pour_package", "I'd be lying if I said I could lift it.", [1], 1, "reject", (), (1,)),
        ("pack_gift_box", "Will I, yeah. Not a hope.", [5], 5, "reject", (), (5,)),
        # reports with a "you" that does nothing
        ("pour_package", "He did the bowl while you were charging.", [], 0, "inform", (), ()),
        (
            "pack_gift_box",
            "The lid seems to have a crack in it, just so you know.",
            [],
            3,
            "inform",
            (),
            (),
        ),
        # "doing both" is both steps asked, not the step at hand
        ("pack_gift_box", "No bother doing both.", [1, 2], 1, "accept", (), (1, 2)),
        # Scots: "ah'll" is "I'll", "dinnae" is "don't", "dae" is "do"
        ("pour_package", "u get bowl ah'll get bag", [], 0, "propose_split", (0,), (1,)),
        ("pack_gift_box", "Dinnae touch the bow, ah'll dae it.", [], 7, "volunteer", (), (7,)),
        # round 11, third part: doing it "for you" is not handing it back; "both for you" is
        (
            "pour_package",
            "Yeah right, like I'm going to cut it for you.",
            [3],
            3,
            "reject",
            (),
            (3,),
        ),
        ("assemble_car", "Both for you, sorry.", [1, 2], 1, "reject", (1, 2), ()),
        ("pour_package", "could u do both, im on a call", [0, 1], 0, "reject", (0, 1), ()),
        # "brb grabbing the ribbons": the speaker is off to do it
        ("pack_gift_box", "brb grabbing the ribbons", [], 4, "volunteer", (), (4,)),
        # "affirmative" / "negative", "plus", "zero problems"
        ("pack_gift_box", "Flap: affirmative. Paper: negative.", [0, 1], 0, "accept", (), (0,)),
        ("pack_gift_box", "Tape plus bow, yes. Lid, no.", [3, 6, 7], 3, "accept", (), (6, 7)),
        ("assemble_car", "Zero problems.", [6], 6, "accept", (), (6,)),
        # "its open" is a report; "hold on the ribbons" holds off them, no correction
        ("pour_package", "its open now", [], 4, "inform", (), ()),
        (
            "pack_gift_box",
            "The lid, yes. Hold on the ribbons for now.",
            [3, 4],
            3,
            "accept",
            (),
            (3,),
        ),
        # a correction's "it" is the thing before it, though the correction names another
        (
            "assemble_car",
            "I'll carry the tray... no wait, u carry it, I'll grab the wheels.",
            [],
            0,
            "propose_split",
            (0,),
            (1,),
        ),
        # "other way round": the split before it, its sides swapped
        (
            "pour_package",
            "You bring the bowl and I'll bring the bag. Actually, other way round.",
            [],
            0,
            "propose_split",
            (1,),
            (0,),
        ),
        # "final answer:" corrects what came before
        (
            "assemble_car",
            "Tray? No, the wheels. Final answer: I will get the tray.",
            [0, 1],
            0,
            "accept",
            (),
            (0,),
        ),
        # unpunctuated: a yes that opens a new sentence is the later answer ("... sure i'll
        # do it later" stays a no: put off)
        (
            "pack_gift_box",
            "ugh im in the middle of a game ok ill fold it",
            [0],
            0,
            "accept",
            (),
            (0,),
        ),
        ("pack_gift_box", "no time now sure ill do it later", [0], 0, "reject", (), (0,)),
    ],
)
def test_round_11_readings_with_the_rules_alone(task, text, pending, next_step, act, robot, human):
    parse = _RULES[task].parse(text, pending=pending, next_step=next_step)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, robot, human)


def test_ya_ya_is_a_yes_and_ta_is_thanks():
    gift = _RULES["pack_gift_box"]
    assert gift.cleaned("ya ya i pour, relax").startswith("yes i pour")
    assert gift.cleaned("see ya") == "see you"
    assert gift.cleaned("ta, mate").startswith("thanks")
    assert gift.cleaned("ta very much") == "thanks very much"


@pytest.mark.parametrize(
    ("text", "human"),
    [
        # a piece that only speaks ill of a thing, beside one that takes another on
        ("I'll tie the bow, but the tape, ugh, I hate that sticky stuff.", (7,)),
        ("The tape, ugh, I hate that sticky stuff, but I will tie the bow.", (7,)),
        ("Bow, yes. The tape, ugh, I hate that sticky stuff.", (7,)),
        # taken on all the same, or spoken well of: both
        ("Bow, yes. The tape, ugh, I hate that sticky stuff, but fine, I will do it.", (6, 7)),
        ("I'll tie the bow, and the tape is easy enough.", (6, 7)),
    ],
)
def test_a_grumble_beside_a_yes_leaves_its_thing_out(text, human):
    parse = _RULES["pack_gift_box"].parse(text, pending=[6, 7], next_step=6)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == ("accept", (), human)


@pytest.mark.parametrize(
    ("task", "text", "pending", "act", "human"),
    [
        # a correction's "just"/"only" narrows all that was named before it
        (
            "pack_gift_box",
            "I'll wrap the tissue and pop the car in. Hmm, no, only the car, actually.",
            [1, 2],
            "accept",
            (2,),
        ),
        (
            "assemble_car",
            "I'll fetch the drill and do the wheels. On second thought, just the wheels.",
            [2, 3],
            "accept",
            (3,),
        ),
        (
            "pour_package",
            "I'll bring all of it over. Actually, just the bowl and the scissors.",
            [],
            "volunteer",
            (0, 2),
        ),
        # not the remark after it ("..., the tissue always tears on me")
        (
            "pack_gift_box",
            "I'll do both. Wait, no, just the car, the tissue always tears on me.",
            [1, 2],
            "accept",
            (2,),
        ),
    ],
)
def test_a_narrowing_correction_keeps_only_what_it_names(task, text, pending, act, human):
    parse = _RULES[task].parse(text, pending=pending, next_step=min(pending, default=0))
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (act, (), human)


def test_a_correction_naming_one_thing_still_replaces_the_last_named():
    parse = _RULES["pour_package"].parse(
        "Fetch me the scissors. Scratch that, just the bowl.", pending=[], next_step=0
    )
    assert (parse.act.value, parse.robot_steps) == ("request_robot", (0,))


@pytest.mark.parametrize(
    ("text", "robot", "human"),
    [
        # a last sentence that turns the split round needs no word of correction before it
        ("You bring the wheels, I will get the drill. Swap that round, then.", (2,), (1,)),
        ("You bring the wheels, I will get the drill. Fine.", (1,), (2,)),
    ],
)
def test_other_way_round_as_a_sentence_of_its_own(text, robot, human):
    parse = _RULES["assemble_car"].parse(text, pending=[1, 2], next_step=1)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (
        "propose_split",
        robot,
        human,
    )


@pytest.mark.parametrize(
    ("task", "text", "robot", "human"),
    [
        # a list belongs to the doer who leads it, to its last thing
        ("assemble_car", "You: the tray and the wheels. Me: the drill.", (0, 1), (2,)),
        (
            "pour_package",
            "I get the bowl, the bag, the scissors. You do the pouring after.",
            (4,),
            (0, 1, 2),
        ),
        # a thing named before a doer in the same sentence is still that doer's
        ("pour_package", "I will bring the bowl, the bag you do.", (1,), (0,)),
    ],
)
def test_a_list_is_its_leading_doers_to_the_end(task, text, robot, human):
    parse = _RULES[task].parse(text, pending=[], next_step=0)
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == (
        "propose_split",
        robot,
        human,
    )


@pytest.mark.parametrize(
    ("task", "text", "human"),
    [
        ("pack_gift_box", "I will do the taping.", (6,)),  # tape, its silent "e" dropped
        ("pack_gift_box", "You fetch the ribbons, I'll do the wrapping and taping.", (5, 6)),
        ("pour_package", "I will do the pouring.", (4,)),  # no "e" to add: pour
    ],
)
def test_a_step_named_by_its_ing_noun(task, text, human):
    assert _RULES[task].parse(text, pending=[], next_step=0).human_steps == human


@pytest.mark.parametrize(
    ("task", "text", "pending", "human"),
    [
        # "for now" narrows nothing: just the thing named
        ("assemble_car", "Only the tray for the moment.", [0, 1], (0,)),
        ("pour_package", "Just the bowl to start with.", [0, 1, 2], (0,)),
    ],
)
def test_just_the_thing_for_now_is_that_thing(task, text, pending, human):
    parse = _RULES[task].parse(text, pending=pending, next_step=pending[0])
    assert (parse.act.value, parse.human_steps) == ("accept", human)


@pytest.mark.parametrize(
    ("task", "text", "pending", "robot", "human"),
    [
        # asked, the person orders the step back to the robot and says why not them
        ("pour_package", "Bring the scissors over to me, I am not getting up.", [2], (2,), ()),
        ("assemble_car", "Pass me the drill, I am not moving from this chair.", [2], (2,), ()),
        # a refusal with no one else named, and one whose "you" is only manners
        ("pour_package", "No, I am not getting the scissors.", [2], (), (2,)),
        (
            "assemble_car",
            "I would rather leave the seats to someone else, if you do not mind.",
            [7],
            (),
            (7,),
        ),
    ],
)
def test_a_refusal_that_orders_the_step_back_hands_it_to_the_robot(
    task, text, pending, robot, human
):
    parse = _RULES[task].parse(text, pending=pending, next_step=pending[0])
    assert (parse.act.value, parse.robot_steps, parse.human_steps) == ("reject", robot, human)
