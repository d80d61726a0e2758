"""The offline language understanding: a human utterance to a dialog act and the steps it means.

The parser is rule-based and grounded in the task. It splits an utterance into clauses at
connectives ("if ... then", "so that", "and then", commas). For each clause it finds who
acts: "I will", "let me" and "leave it to me" mean the human; "you", "could you" and bare
imperatives mean the robot. It then finds which steps the clause means, scoring every
remaining low-level step by the objects, aliases, places and verbs it shares with the
clause, and preferring whole abstract steps when their names or aliases are used. Bare
answers and pronouns ("ok", "sure", "that one", "it") refer to the pending request.
Clauses are combined into one act: both sides given steps is a split; only the human's
is volunteering (or accepting, when it matches the pending request); only the robot's is
a request, or a refusal when the human hands back what was asked of it.

Sentiment is VADER's compound score (vaderSentiment ships its lexicon). It only shades the
helpfulness estimate: the act carries refusals, which VADER often scores as neutral.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import Enum
from functools import cache, lru_cache

from micobot.agent import Agent
from micobot.dialog import actmodel, cues, verifier
from micobot.dialog.acts import HumanAct
from micobot.dialog.gated import Gated, Substitutions, gated
from micobot.dialog.grammar import activity
from micobot.task import Furniture, Step, Task, TaskObject
from micobot.taskcache import BoundedCache

_CONTRACTIONS = (
    (r"\bi'm\b", "i am"),
    (r"\bi'll\b", "i will"),
    (r"\bi'd\b", "i would"),
    (r"\bi've\b", "i have"),
    (r"\byou'll\b", "you will"),
    (r"\b(he|she|we|they)'ll\b", r"\1 will"),  # "she'll cut it": a carer speaking for someone
    (r"\b(he|she|we|they)'d (like|love|rather|prefer|sooner)\b", r"\1 would \2"),
    (r"\byou're\b", "you are"),
    (r"\byou'd\b", "you would"),
    (r"\b(you|we|they)'ve\b", r"\1 have"),
    (r"\blet's\b", "let us"),
    (r"\bcan't\b", "can not"),
    (r"\bcannot\b", "can not"),
    (r"\bwon't\b", "will not"),
    (r"\bdon't\b", "do not"),
    (r"\bdoesn't\b", "does not"),
    (r"\bdidn't\b", "did not"),
    (r"\bneedn't\b", "need not"),
    (r"\bshouldn't\b", "should not"),
    (r"\bwouldn't\b", "would not"),
    (r"\bcouldn't\b", "could not"),
    (r"\bhaven't\b", "have not"),
    (r"\bain't\b", "is not"),
    (r"\bisn't\b", "is not"),
    (r"\baren't\b", "are not"),
    (r"\bthat's\b", "that is"),
    (r"\bit's\b", "it is"),
    (r"\bthere's\b", "there is"),
    (r"\bshan't\b", "shall not"),
    (r"\b([a-z]+ing)'s\b", r"\1 is"),  # "the cutting's on me"
    (r"\bwhat's\b", "what is"),
    (r"\bone's\b", "one is"),
    (r"\btake care of\b", "handle"),
)
# Clause boundaries; the captured connective tells how clauses relate.
_SPLIT = gated(
    r"\s*(?:[,;:.!?]+|\b(?:and then|so that|(?<!not )(?<!not quite )so(?! sure\b| much\b| good\b)|"
    r"then|and|but|if|once|after|before|while|only if)\b|"
    r"(?<=@[ae]\d) (?=(?:the |that |this )?@[ae]\d+ (?:is|are|was|were|'s)\b))\s*"
)
_SENTENCE_END = re.compile(r"[.!?;]")
# the "you" of manners after "if": "..., if you don't mind", "if you would", "if you please"
_MANNERS = gated(r"^you (?:do not|would not) mind\W*$|^you (?:please|would|could)\W*$")
_DOER_WORDS = frozenset(["you", "me", "i", "her", "him", "myself", "yourself"])
_IN_A_LIST = (",", "and")  # what joins the things of a list
_HUMAN_SUBJECT = gated(
    r"^(?:(?:ok|okay|sure|yes|yeah|fine|alright|sigh|then|now|first|also|just)\s+)*"
    r"(?:i\b(?!\s+(?:think|prefer|would prefer|would sooner|would rather))|let me\b|me\b|"
    r"myself\b|going to (?!be\b)|about to\b|"
    # a carer or therapist speaking for the person they came with ("she will cut it", "he
    # can manage the seats"): the human side of the task
    r"(?:he|she)\s+(?:will|can|could|shall|is going to|is able to|would like to|manages?|"
    r"is (?:doing|getting|fetching|bringing|taking|handling|on))\b(?!\s+not\b)|"
    r"let (?:him|her) (?!off\b|down\b|know\b)[a-z]+)"
)
_HUMAN_ANYWHERE = gated(
    r"\b(?:leave (?:it|that|this|the [a-z@0-9 ]+) to me|leave [a-z@0-9 ]+ to me|i will|i can|"
    r"i could|(?:is|are|s|'s) (?:mine|on me|my job|my part)|herself|himself|"
    r"you (?:want|would like|need) me to)\b|@[ae]\d+ (?:mine|on me)\b"  # "you want me to get it?"
)
# "only the bowl I take", "the tape I do": the person acts, in any word order (not "I think
# you should ...", "I need you to ...")
_I_ACT = gated(
    r"\bi (?!think|guess|mean|meant|hope|wish|know|need|want|said|told|heard|see|saw|wonder|"
    r"suppose|believe|would like|would love|would rather|would prefer|would sooner|prefer|"
    r"am not sure|have no|do not know|"
    r"do not think|do not mind|hate|love|like|asked)[a-z]+"
)
_OBJECT = gated(r"\b(?:it|them|that|this|those|these|em)\b")
_AS_WELL = gated(r"\b(?:as well|too|also)\b")
# the speaker (or the one they speak for) taking a step on: a modal or a doing verb
_TAKES_ON_SELF = gated(
    r"\b(?:i|we|he|she|me)\b(?: [a-z]+)?? (?:will|shall|can|could|would|am going to|"
    r"am gonna|do|does|did|am doing|get|grab|bring|fetch|take|handle|manage|sort|try)\b|"
    r"\blet me\b|\bleave (?:it|that|them|those) (?:to|with) me\b"
)
GRUMBLE_BELOW = -0.3
"""VADER's compound score at or under which a piece speaks ill of what it names."""
_ONLY_MENTION = gated(r"^(?:only|just) (?:the |that |this )?@[ae]\d+$")
_BARE_MENTION = gated(r"^(?:only |just )?(?:the |that |this |those |these )?@[ae]\d+$")
# a piece that only names things ("the tray and the wheels", "just the tape, love"), not
# one that says something of them ("that window looks fiddly"): what is left of it when
# these go is at most a word
_MENTION_WORDS = gated(
    r"\b(?:only|just|and|or|also|the|that|this|those|these|both|too|please|then|plus|"
    r"as well)\b|@[ae]\d+|[^\w\s']"
)
# "all but ...", "everything except ...", "I'll bring everything but ..."
_ALL_BUT_HEAD = (
    r"^(?:(?:ok|okay|sure|yes|fine|right|alright)\W+)?"
    r"(?:i (?:will|can|could|shall) (?:do|take|manage|handle|bring|get|grab|fetch) )?"
    r"(?:all|everything|every one|both|the lot|all of (?:it|them))\s+"
    r"(?:but|except(?: for)?|apart from|other than|besides|bar|save)\b"
)
# "All but the last.": the whole line one piece, whatever its "but"
_ALL_BUT = gated(_ALL_BUT_HEAD + r"[^.;!?]*[.!]?$")
# "All but the lid.", "Everything except the seats.", "I'll bring everything but the
# parcel, it's heavy": every pending step but the ones named after the "but"
_ALL_BUT_NAMED = gated(_ALL_BUT_HEAD + r"\s+(?P<named>[^,.;:!?]+)")
_GREETING = gated(
    r"^(?:hello|hi|hey|hiya|howdy|good (?:morning|afternoon|evening|day)|greetings|yo)"
    r"(?: there| robot| again| everyone| you)?[ ,.!]*(?:robot|there)?[ .!]*$"
)
# "leave it to me", "I've got it": what was just named, the speaker's
_LEAVE_IT = gated(
    r"\bleave (?:it|that|this|them) (?:to|with) me\b|^i (?:have )?got (?:it|this|that|them)\W*$"
)
_FAULT = (
    r"stuck|blunt|dead|broken|missing|empty|flat|jammed|gone|lost|torn|ripped|tangled|wet|dirty|"
    r"bent|loose|short|crooked|wonky|cracked|squashed|crushed|dented|gone missing|undone|"
    r"crumpled|creased|wrinkled|scratched|stained|smudged"
)
# "a bit" as "somewhat" ("a bit tied up", "a bit heavy"), not a drill bit
_A_BIT = gated(
    r"\ba bit (?=(?:of|more|less|much|too|late|later|early|busy|tired|heavy|tricky|fiddly|hard|"
    r"difficult|short|long|loose|tight|slow|far|[a-z]+(?:ed|y|ish))\b)"
)
_STATE = gated(
    r"@[ae]\d+ (?:(?:is|are|'s|'re) (?:here|out|done|ready|charged|there|in place|sorted)|"
    r"(?:is|are|'s|'re) (?:\w+ )?already)\b|\balready (?:here|out|done|there|in)\b|"
    # how a thing is: "the scissors are blunt", "the bit's stuck", "one wheel is missing"
    r"@[ae]\d+(?: \w+)? (?:is|are|'s|'re|was|were|seems?|looks?|does not seem|do not seem|"
    r"does not look|do not look)(?: to be)?"
    r"(?: not| still| too| so| very| a bit| a little| totally| completely| all| kind of)*"
    rf" (?:{_FAULT}|charged|on the|in the|under the|not on|not in|not there)\b|"
    # what happened to a thing: "the tissue paper ripped", "the ribbon came undone"
    r"@[ae]\d+ (?:just |has |have )?(?:ripped|tore|torn|broke|snapped|fell|came undone|came off|"
    r"slipped|spilled|spilt|cracked|bent|jammed|split|been (?:applied|done|put on|wrapped|"
    r"attached|fitted|taped|folded))\b|"
    # "that bowl's got a crack in it", "the box has a hole"
    r"@[ae]\d+ (?:'s|has|have) (?:got )?(?:a |an )?(?:crack|hole|tear|rip|dent|chip|leak)|"
    # "that ribbon's wrapped": a thing as the work left it
    r"@[ae]\d+ (?:is|are|'s|'re) (?:now |all |already )?(?:wrapped|opened|open|cut|poured|"
    r"attached|fitted|swapped|switched|folded|taped|tied|mounted|covered)\b|"
    # "Tape's on.", "window's in now", "Wheels on.": a thing in its place
    r"^(?:the )?@[ae]\d+ (?:on|done|sorted)(?: now)?\W*$|"
    r"@[ae]\d+ (?:is|are|'s|'re) (?:now )?(?:on|in|off|up)(?: now)?(?:$|[,.;!?])"
)
_LEAVE_TO_YOU = gated(
    r"\bleave (?:that|it|this|them|those|that one|this one|the rest|@[ae]\d+|the @[ae]\d+) "
    r"(?:to|with|for) (?:you|yourself)\b|"
    # "I'd like you to place the bow", "it makes more sense for you to bring me the drill"
    r"\bi (?:would like|want|need|would prefer|would rather|would love) (?:for )?you to\b|"
    r"\b(?:sense|better|easier|quicker) for you to\b"
)
# a "you" that does nothing: "I'll fetch it for you", "thank you", "you're very kind"
_YOU_NOT_DOING = gated(
    r"\b(?:for|to|with|from|than|thank|behind|near|beside|about|without|of) you\b|"
    # "... while you were charging", "so you can skip that" ("just so you know" is a remark
    # that cleaning takes out)
    r"\b(?:while|when) you (?:were|are|was)\b|^you (?:were|was)\b|"
    r"\byou (?:can|could|may) (?:skip|forget|ignore|cross off|tick off)\b|"
    r"\byou are (?:very |so |too |such )?(?:kind|welcome|sweet|a star|a gem|great|brilliant|"
    r"good|lovely|a dear|an angel)\b"
)
# "Swap it? With these fingers? ...", "Tape? I don't do tape.": the request said back as a
# question, no order
_ECHO_ASK = gated(r"^((?:the |that |my )?(?:@[ae]\d+|[a-z]+)(?: (?:it|them|that|those|this))?) ?\?")
# "fetch your drill", "go get your bag": the robot's thing, not the robot doing it (but
# "that's your job": the robot's part)
_YOUR_THING = gated(
    r"(?<=[a-z] )your (?!(?:job|turn|department|problem|call|task|responsibility|lookout|area|"
    r"domain|side|end|part|share|work)\b)"
)
# "that may be difficult for me": how a step seems to the speaker, not a fetch for them
_JUDGED_FOR_ME = gated(
    r"\b(?:difficult|hard|easy|much|tricky|heavy|fiddly|impossible|possible|good|bad|fine|"
    r"ok|okay|tough|awkward|far|high|low|big|small|complicated|tiring|painful|enough|a lot) "
    r"for (?:me|us)\b"
)
# "hand me the pouch", "be a love and fetch the snippers": a fetch of a thing the task does
# not name, which is most likely the next thing to fetch
_FETCH_UNNAMED = gated(
    r"^(?:(?:please|just|yo|hey|so|and|now|okay|ok|right|can you|could you|would you|will you|"
    r"be a love and|be a dear and|go and|go)\s+)*(?:pass|hand|give|bring|get|fetch|grab|chuck|"
    r"toss)(?: me| us)? (?:the|that|this|my|those|these) [a-z]"
)
# a thing that is not as it should be: a report of how things are, even beside a "can't"
_FAULTY = gated(
    rf"@[ae]\d+(?: \w+)? (?:is|are|'s|'re|was|were|seems?|looks?)(?: to be)?"
    rf"(?: not| still| too| so| very| a bit| totally| completely)* (?:{_FAULT})\b|"
    r"@[ae]\d+ (?:'s|has|have|seems to have|seem to have) (?:got )?(?:a |an )?"
    r"(?:crack|hole|tear|rip|dent|chip|leak)"
)
_VAGUE = gated(
    r"\bthe (?:little |big |small |old )?([a-z]+) (?:thing|thingy|thingie|thingamajig|doohickey|"
    r"gadget|bit|one|piece)\b"
)
_UNDER_WAY = gated(
    r"^(?:(?:ok|okay|sure|yes|fine|right)\s+)*(?:the |that |this )?@[ae]\d+ (?:'s|is|are) "
    r"(?:going|getting|being)\b(?! to be)"
)
_QUESTION_LEAD = gated(
    r"^(?:should|shall|can|could|do|did|may|must|would|will|am|where|what|how|when|why|which)\b"
    r"(?! we say| about i| if i)"  # "shall we say I fetch the bowl": a proposal
)
_BY_ROLES = (HumanAct.PROPOSE_SPLIT, HumanAct.REQUEST_ROBOT)
_ASKS = gated(r"\?|^(?:[a-z]+,? )?" + _QUESTION_LEAD.pattern.lstrip("^"))
_COMMITTING = frozenset(
    [
        HumanAct.ACCEPT,
        HumanAct.REJECT,
        HumanAct.VOLUNTEER,
        HumanAct.REQUEST_ROBOT,
        HumanAct.PROPOSE_SPLIT,
    ]
)
_NOT = gated(r"\b(?:not|never|no longer|nor)\b")
# "pass me the scissors", "hand me the drill": the robot brings it
_FOR_ME = gated(
    r"^(?:please |just |can you |could you )*(?:pass|hand|give|bring|get|fetch|grab|find|chuck|"
    r"toss|throw) (?:me|us|her|him)\b|\bfor (?:me|us)\b"  # "hand her the wheels": her carer asks
)
_FOR_ME_LATER = gated(r"[,.;!?]\s*(?:pass|hand|give) me\b")  # "ok, hand me the bit"
_WH = gated(r"(?:which|what|where|why|how(?! about)|when|who|whose)\b")
_PART = gated(
    r"\b(?:but|only|just|except|not the|that is it|that is all|no|not|though|declined|rejected)\b"
)
_IF_YOU = gated(r"\b(?:only if|if|as long as|provided) you\b")
# a thing and whose it is: "bowl me, bag you", "the car is yours", "the package is for you"
_WHOSE = gated(
    # the thing, or the work by its "-ing" noun ("wrapping me, ribbons you")
    r"^(?:the |that |this )?"
    r"(?:@[ae]\d+|(?!(?:(?:no|some|any|every)?th|br|str)ing\b)[a-z]{2,}ing),? "
    r"(?:((?:is |are |'s )?mine|(?:is |are |'s )(?:for|on) me|"
    r"(?:is |are |'s )?me)|(?:is |are |'s )?yours|(?:is |are |'s )(?:for|on) you|you|u)\W*$"
)
# "Ribbons, you. Wrapping, me.", "Cutting? Mine.": a short piece and the side it goes to,
# said apart, are one piece ("ribbons you"), as "bowl me, bag you" is
_SIDE_AFTER = gated(
    r"(?:^|(?<=[.;!?,] ))((?!(?:no|nope|nah|yes|yeah|ok|okay|sure|fine|thanks|thank|and|but)\b)"
    r"(?:the |that |this )?[a-z']{3,}(?: [a-z']{3,})?)[,.:?!]+ (mine|yours|you|me)"
    r"(?=[,.;!?]|$)"
)
# "Don't go hunting for the bit, I'll get it.", "I'd rather you didn't pour it. I'll do
# it.": the robot told to keep off what the speaker then takes on
_KEEP_OFF = gated(
    r"^(?:(?:oh|hey|oi|wait|nah|no)\W+)?(?:(?:please|just)\s+)?"
    r"(?:do not|i would rather you did not|you do not need to|there is no need to|no need to|"
    r"you need not)\b(?P<clause>[^,.;!?]*)"
)
_TAKE_IT_ON = gated(
    r"(?:^|[,.;!?]\s*)(?:so |then |oh |just )?(?:(?:i will|i shall|i can|i go|i am going to|"
    r"let me)(?: (?:do|get|go|fetch|grab|find|handle|sort|take care of|pour|cut|put|sort out))?"
    r"(?: (?:it|that|them|this|one|those))?(?: (?:myself|meself|mesen|mysen))?|"
    r"leave (?:it|that|this|them) (?:to|with) me|(?:i have|i have got|i got) (?:it|this|that)|"
    r"mine|that is mine|it is mine|(?:that|this|it) is my (?:job|department|task|area|thing))"
    r"\s*[.!]*$"
)
_THING_PLEASE = gated(
    r"^(?:the |that |those )?@e\d+(?: (?:in|on|into|onto|over|to) [^,]*)?,? please\W*$"
)
_THE_REST = gated(
    r"\b(?:the rest|everything else|all the rest|all of the rest|the others)\b|^rest\b"
)
# "..., you do the tray. No wait, other way round.": the split before it, its sides swapped
# "just the flap for now": a time that narrows nothing (not "leave the bag for now")
_ONLY_FOR_NOW = gated(
    r"(?:^|(?<=[,.;!?] ))((?:only|just) (?:the |that |this )?@[ae]\d+),? "
    r"(?:for now|for today|for the moment|for the time being|to start with|for a start)"
    r"(?=\W*$|[,.;!?])"
)
_OTHER_WAY = gated(
    r"^(?:(?:no|the|it is|make it|do it|actually|rather)\W+)*(?:the )?(?:other way (?:a)?round|"
    r"reverse(?: that| it)?|swap (?:that|it|them) (?:a)?round|vice versa)"
    r"(?:,? (?:actually|then|please|i think|sorry|instead))*\W*$"
)
# "I'll get the bowl. You get the other two.": of the steps asked, those not named
_THE_OTHER_ASKED = gated(r"\bthe other (?:two|three|one|ones)\b(?! @)")
_YOU_DO = gated(
    r"(?:^|[,.;!?]\s*)(?:no way,? )?you (?:do|put|go|get|grab|bring|take|pour|fetch|carry|handle|"
    r"find|fold|wrap|cut|place|move)\b"
)
_CAN_YOU_THEM = gated(
    r"\b(?:can|could|would) you (?:[a-z]+ )?(?:get|do|bring|grab|take) (?:them|it|that|both)\b"
)
_CHAT = gated(
    r"\b(?:i|my|we|our|weather|today|hungry|tired|like|love|hope|sister|brother|friend|work)\b"
)
_PIECES = gated(r"[.;!?]|,|\bbut\b|\bthough\b|\bexcept\b")
# an answer's parts: "Scissors, yes. Bag, no." keeps each thing with its answer
_ANSWER_PIECES = gated(
    # every piece below begins with one of these characters: the guard lets the regex skip
    # the other places of a line at once, instead of trying twenty alternatives at each
    r"(?=[.;!?, ]|\b[bteh])(?:"
    r"[.;!?]+|\bbut\b|\bthough\b|\bexcept\b|\bhowever\b|"
    # a comma before a "not" ("the tray and the drill, not the wheels"), or after an answer
    # ("car yes, tissue no"); not the one in "Scissors, yes."
    r",(?=\s*(?:not|never|can not|will not|i can not|i will not)\b)|"
    # ... and before a thing with a "not" after it ("the wrapping I'll do, tape not")
    r",(?=\s*(?:the )?[a-z]+(?: [a-z]+)? (?:not|no|nope|nah)\s*(?:[.;!?]|$))|"
    r"(?<=\byes),|(?<=\bno),|(?<=\bok),|(?<=\bokay),|(?<=\bfine),|"
    r"(?<=\bsure),|"
    # unpunctuated ("wheels yes bit no", "i will get the tray not the wheels"): after a
    # yes or no that follows a word, and before a "not the"
    r"(?<=\w yes) (?=\w)|(?<=\w no)(?<!are no)(?<!is no)(?<!'s no) "
    r"(?!(?:problem|trouble|worries|bother|way|need|rush|hurry|chance|thanks|idea|sweat|issue)s?\b)"
    r"(?=\w)|(?<=\w) (?=not (?:the|that|this|those|these|my)\b)"
    r")"
)
_DOER_FETCHES = gated(
    r"\b(?:you|i)(?: will| can| could| shall| just)? (?:go )?(?:fetch|get|bring|grab|find|carry)"
    r"\b(?! @)|^(?:fetching|getting|bringing|grabbing|finding|carrying),? (?:you|i) do\b"
)
_NEXT_I_WILL = gated(r",\s*(?=i (?:will|can|shall|could|am going to) (?!not\b))")
# a piece that only names things ("the drill or the wheels"): it continues the one before
_ELLIPSIS = gated(
    r"^(?:(?:and|or|nor|also|too|then|the|a|an|that|this|those|these|@[ae]\d+)\b\s*)+$"
)
# "just the drill", "lid only": the named part of a request, and nothing else
# words that may take in the whole request ("I'll get it and put it in", "both", "that")
_WHOLE_ASK = gated(
    r"\b(?:it|them|em|both|all|everything|that|those|these|the lot|each)\b(?! (?:the )?@)|"
    # a verb that takes on a thing's whole business: "I'll handle the scissors"
    r"\b(?:handle|take care of|deal with|sort out|see to|look after)\b"
)
_ADDS = gated(_AS_WELL.pattern + r"(?:,? why not)?\W*$")  # "..., the bag too", at the end
_JUST = gated(r"\b(?:just|only) (?=(?:the |that )?[a-z])")
_WHOLE = gated(r"\b(?:both|all|everything|them|the lot)\b")
_ANY_OF = gated(
    r"\b(?:those|these|them|both|all (?:of|the|three|two|four)|either|neither|any|or|and)\b"
)
_ONLY = gated(r"\b(?:only|just|alone|that is it|that is all|nothing else)\b")
_ROBOT_SUBJECT = gated(r"\b(?:you|your|yourself|yours)\b")
_NEGATIVE = gated(
    r"^(?:no|nope|nah|not)\b|\b(?:rather not|can not|will not|do not|not now|not at the moment|"
    r"not doing|am busy|i am busy|maybe later|why would i|your job|not the|no way|never|need not|"
    r"am not|"
    r"no need|shall not)\b"
)
_REFUSE = gated(
    r"^(?:no|nope|nah)\b|\b(?:why would i|no way|not doing|i am busy|your job|do it yourself|"
    r"rather not|not now|not at the moment|maybe later|i am not)\b"
)
_ACCEPT = gated(
    r"^(?:ok|okay|sure|yes|yeah|yep|fine|alright|all right|of course|certainly|absolutely|"
    r"happy to|will do|no problem|sounds good|if i must|sigh)\b|\b(?:leave it to me|i will do it|"
    r"i can do that|i will do that|i will take care|i will handle|i can do it|i will help)\b"
)
_SMALLTALK = gated(
    r"\b(?:thanks|thank you|good job|great job|nice|well done|awesome|you are doing great|"
    r"hurry up|taking forever|whatever|finally|took you long enough|looks good|cool|wow)\b"
)
_INFORM = gated(
    r"\b(?:there (?:is|are)|is not|are not|isn't|missing|still|did not work|didn't work|failed|"
    r"dropped|missed|broke|fell|laying|lying|squished|would be nice|is on|are on|is in|wrong|"
    r"oops|did not make it|not there|you failed|you missed|you dropped)\b"
)
_REQUEST_CUE = gated(
    r"\b(?:could you|can you|would you|will you|please|you should|i think you|would you mind|"
    r"your turn|handle|yourself|yours|"
    r"(?<!to )go(?! (?:round|around|in|on|through|with|off|out|well|wrong|far)\b))\b"
)
# "get it", "do that", "wrap them": the pending (or just named) steps
_DOING_IT = gated(
    r"\b(do|does|get|grab|bring|fetch|handle|take|sort|manage|wrap|fold|open|pour|cut|tie|"
    r"find|switch|swap|attach|fit|put|pop|place|stick|lay|set|move|carry|drill|tape|cover|mount|"
    r"install|change|replace|screw|search|look|hunt)"
    r"(?:(?<=put|cut|get|set|pop)[tp]|(?<=wrap|swap)p)?(?:ing)?(?: for)? "  # "putting it"
    r"(?:it|that|this|them|those|that one|this one|(?<!do )(?<!doing )both(?: of them)?)(?!\s*@)"
    r"(?! (?:to|on|in|into|onto|with|from) @)(?! (?:in|into|onto) (?:the |a |my |your )@)\b"
)
_GENERIC_DOING = frozenset(["do", "does", "get", "grab", "take", "handle", "sort", "manage"])
# "everything", "the lot", "all of it": every remaining step ("except" the ones named)
_EVERYTHING = gated(
    r"\b(?:everything|the lot|all of it|the whole thing|the whole lot|all the steps|it all|"
    r"all of them|every step|all the work)\b(?! else)"
)
# what a narrowing correction narrows ("I'll do both. Well, just the car.")
_ALL_OF_THEM = gated(r"\b(?:both(?: of them)?|the two of them|everything|all of it|all of them)\b")
_BUT_FOR = gated(r"\b(?:except|but|apart from|other than|besides|bar)\b")
_REFERRING = gated(r"\b(?:it|them|those|that one|this one)\b")
_PRONOUN_ONLY = gated(
    r"^(?:it|that|this|that one|this one|the rest|them|those|that part|this part|do it|do that)$"
)
_FILLER_WORDS = (
    "a an the to of on in into onto with for me my your it that this please could would can "
    "will you i we us let just now then first also and so up down at from some"
)
_FILLER = frozenset(_FILLER_WORDS.split())
_VERBS: dict[str, tuple[str, ...]] = {
    "pickplace": (
        "bring",
        "fetch",
        "get",
        "put",
        "place",
        "move",
        "carry",
        "take",
        "grab",
        "set",
        "lay",
        "pick",
        "hand",
        "give",
        "fetch",
        "pop",
        "stick",
        "chuck",
        "pass",
        "find",
        "locate",
        "search",
        "look",
        "hunt",
    ),
    "pick_open_place": ("open", "cut", "unseal", "uncork", "snip", "slit", "slice"),
    "pick_pour_place": ("pour", "empty", "tip", "fill", "dump"),
    "put_on": ("put", "attach", "assemble", "screw", "drill", "install", "mount", "fit"),
    "switch": ("switch", "change", "swap", "replace", "put", "mount", "fit"),
    "fold": ("fold", "assemble", "fold down"),
    "cover": ("cover", "close", "lid", "seal", "put"),
    "wrap": ("wrap", "tie"),
    "cut_put": ("cut", "tape", "stick"),
    "wipe": ("wipe", "clean", "scrub"),
    "turn_on": ("turn", "switch", "heat", "preheat", "start"),
    "light": ("light", "ignite"),
}

_GERUND = gated(r"^(?:(?:ok|okay|sure|yes|fine|right|alright|on it)\W+)*([a-z]{3,}ing)\b(?!.*\?$)")
_PUT_ON = gated(
    r"\b(?:put|putting|popping|pop|place|placing|stick|sticking|bolt|bolting) (?:on\b|"
    r"(?:the |them |it |those |these )?(?:@e\d+ )?on\b(?! (?:the |a |to |top of )?@))"
)
_ALL_VERBS = frozenset(v for verbs in _VERBS.values() for v in verbs)
_VERB_SETS: dict[str, frozenset[str]] = {k: frozenset(v) for k, v in _VERBS.items()}
_NO_VERBS: frozenset[str] = frozenset()


class _Doer(Enum):
    """Who a clause says acts, before clauses without a subject take their neighbours'."""

    HUMAN = Agent.HUMAN
    ROBOT = Agent.ROBOT
    ORDER = None  # a bare verb: an order to the robot, unless it continues someone's sentence


@dataclass(frozen=True)
class Parse:
    """What an utterance does.

    Attributes:
        act: The dialog act.
        robot_steps: Low-level steps (0-based) it gives to the robot.
        human_steps: Low-level steps it gives to the human (for accept and reject: the steps
            accepted or refused; a refusal that hands them to the robot, "you do it", has
            them as ``robot_steps`` instead).
        sentiment: VADER's compound score in [-1, 1].
        confidence: How sure the reading is, in [0, 1]; below :data:`UNCLEAR_BELOW` the act
            is ``unclear`` and the steps are what the robot would confirm.
        retracts: The person takes back what the robot understood before ("No, that's not
            what I said").
    """

    act: HumanAct
    robot_steps: tuple[int, ...] = ()
    human_steps: tuple[int, ...] = ()
    sentiment: float = 0.0
    confidence: float = 1.0
    retracts: bool = False

    def to_json(self) -> dict[str, object]:
        return {
            "act": self.act.value,
            "robot_steps": [s + 1 for s in self.robot_steps],
            "human_steps": [s + 1 for s in self.human_steps],
            "sentiment": round(self.sentiment, 4),
            "confidence": round(self.confidence, 3),
        }


UNCLEAR_BELOW = 0.5
"""A reading less sure than this is ``unclear``: the robot asks back before it commits
anyone."""

OVERRIDE_ABOVE = 0.7
"""When the rules find no commitment in a line (a remark, a question, nothing) and the
learned act model gives a committing act at least this, the model's act is taken, with the
steps the rules find for it ("why not lol" to a request: an acceptance)."""

KNOWN_WORDS = 0.7
"""The learned act model's opinion counts only when it knows at least this share of the
utterance's words (it says "accept" to "I refuse." if it never saw "refuse")."""


class OfflineParser:
    """Understands a task's human utterances without a language model.

    Args:
        task: The task whose steps, objects and aliases utterances refer to.
        acts: The learned act model that fills the rules' gaps (:mod:`micobot.dialog.actmodel`):
            ``True`` for the one shipped, ``False`` or ``None`` for the rules alone.
        verify: The verifier that chooses among the rules' and the act model's readings and
            gives the chosen one its confidence (:mod:`micobot.dialog.verifier`): ``True``
            for the one shipped, ``False`` or ``None`` to take the rules' reading, with the
            act model filling their gaps. It needs the act model.
    """

    def __init__(
        self,
        task: Task,
        *,
        acts: actmodel.ActModel | bool | None = True,
        verify: verifier.Verifier | bool | None = True,
    ) -> None:
        self.task = task
        self.acts = actmodel.shipped() if acts is True else (acts or None)
        self.verifier = verifier.shipped() if verify is True else (verify or None)
        self._entities: list[tuple[str, list[str]]] = []
        entities: list[TaskObject | Furniture] = [*task.objects, *task.furniture]
        for e in entities:
            names = [e.name.replace("_", " "), *(a.lower() for a in e.aliases)]
            self._entities.append(
                (e.name, sorted({_normalise(n) for n in names if n}, key=len, reverse=True))
            )
        self._entity_patterns = [_pattern(words) for _, words in self._entities]
        # each word of a thing's names, and the thing's first name, for "the hex thingy"
        # and for spelling slips ("the ribons"): a word of one thing only
        owners: dict[str, set[int]] = {}
        for i, (_, words) in enumerate(self._entities):
            for phrase in words:
                for word in phrase.split():
                    if len(word) >= 3 and word not in _FILLER:
                        owners.setdefault(word, set()).add(i)
        self._owned = {w: next(iter(o)) for w, o in owners.items() if len(o) == 1}
        self._known = frozenset(owners)
        self._memo_from: dict[int, tuple[Step, ...]] = {}  # the steps from one on
        self._memo_close: dict[str, str | None] = {}  # a word's close spelling, once looked up
        # a text's tokens, clauses and steps for each side, once worked out: the rules'
        # readings and the verifier's candidates read the same words
        self._memo_tokens: BoundedCache[str] = BoundedCache(512)
        self._memo_clauses: BoundedCache[tuple[tuple[str, Agent | None], ...]] = BoundedCache(512)
        self._memo_sides: BoundedCache[tuple[frozenset[int], frozenset[int], bool]] = BoundedCache(
            512
        )
        # the task itself, as its title says it and as the robot's words do ("pour the
        # package into the bowl"): an instruction, not a step
        self._titles = tuple({_normalise(task.title), _normalise(activity(task))} - {""})
        self._abstract_words = [
            sorted({_normalise(n) for n in (a.name, *a.aliases)}, key=len, reverse=True)
            for a in task.plan
        ]
        self._abstract_patterns = [
            _pattern([w for w in words if len(w.split()) >= 2]) for words in self._abstract_words
        ]

    def _names_task(self, text: str) -> bool:
        return any(title in text for title in self._titles)

    def sentiment(self, text: str) -> float:
        return _compound(text[:2000])

    def parse(self, text: str, *, pending: Sequence[int] = (), next_step: int = 0) -> Parse:
        """The act of ``text``.

        Args:
            text: What the human said (any text; never raises).
            pending: The steps of the robot's pending request to the human, if any.
            next_step: The first step not yet done; earlier steps are not meant, except
                those of the pending request.
        """
        read = self._reading(text, pending, next_step)
        if isinstance(read, Parse):
            return read
        heard, clean, meant, pending = read
        unsure_below = UNCLEAR_BELOW
        if self.acts is not None and self.verifier is not None:
            cands, ctx = self._candidates(heard, clean, meant, pending, next_step)
            rules = heard
            heard = self._verified(heard, cands, ctx)
            # a request of the robot that the rules read is answered (what it can do, taken;
            # what it cannot, said), which commits no one the person did not name: the robot
            # has nothing to confirm, so it is not doubted (one the act model proposed is)
            asked_robot = heard.act is HumanAct.REQUEST_ROBOT and heard.act is rules.act
            unsure_below = 0.0 if asked_robot else self.verifier.threshold
        elif self.acts is not None:
            heard = self._weighed(heard, clean, pending, next_step)
        if pending and heard.act is HumanAct.OTHER:
            # words that answer the robot's request with nothing the rules or the model can
            # read ("brb", "Will I 'eck as like"): the robot asks back rather than take them
            # for no answer (on corpora h and i as they arrived, none of ten such readings
            # was right)
            heard = replace(heard, human_steps=pending, confidence=min(heard.confidence, 0.3))
        if heard.confidence < unsure_below or (pending and heard.act is HumanAct.OTHER):
            return replace(
                heard,
                act=HumanAct.UNCLEAR,
                robot_steps=tuple(sorted(heard.robot_steps)),
                human_steps=tuple(sorted(heard.human_steps)),
            )
        return heard

    def candidates(
        self, text: str, *, pending: Sequence[int] = (), next_step: int = 0
    ) -> tuple[list[verifier.Candidate], verifier.Context] | None:
        """The readings the verifier chooses among for ``text``, and what it knows of the
        line; ``None`` when the line is settled without it (nothing said, a greeting, a
        retraction) or there is no act model. ``scripts/train_verifier.py`` fits on these."""
        read = self._reading(text, pending, next_step)
        if isinstance(read, Parse) or self.acts is None:
            return None
        heard, clean, meant, pending = read
        return self._candidates(heard, clean, meant, pending, next_step)

    def _reading(
        self, text: str, pending: Sequence[int], next_step: int
    ) -> Parse | tuple[Parse, str, str, tuple[int, ...]]:
        """The rules' reading of ``text`` with the cleaned line, whether it corrects itself
        and the pending steps; or the final reading when nothing more is to be weighed."""
        text = text if isinstance(text, str) else ""
        clean = self.cleaned(text)
        mood = self.sentiment(text) if clean else 0.0
        if not clean:
            return Parse(HumanAct.OTHER, sentiment=mood)
        pending = tuple(dict.fromkeys(pending))  # each step once, in the order asked
        if _GREETING.match(clean):  # "Hello there!", "Good morning, robot.": an opening
            return Parse(HumanAct.OTHER, sentiment=mood)
        if cues.retracts(clean):
            return Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood, retracts=True)
        meant = cues.after_correction(clean)
        if meant != clean and _ADDS.search(meant):
            # "Just the drill... no, you know what, I'll do the wheels as well": the
            # correction adds to what it follows
            meant = f"{cues.before_correction(clean).rstrip(' ,.;:!?')}, and {meant}"
            meant = _JUST.sub("", meant)
        elif meant != clean:
            meant = self._substituted(clean, meant) or self._referred(clean, meant) or meant
        turned = self._turned_round(clean, meant, pending, next_step, mood)
        meant = _SIDE_AFTER.sub(r"\1 \2", meant)  # "Ribbons, you. Wrapping, me."
        heard = turned or self._heard(meant, pending, next_step, mood)
        if (
            pending
            and heard.act is HumanAct.ACCEPT
            and cues.takes_back_yes(clean, meant)
            and not _PART.search(meant)  # not "no, just the window"
        ):
            heard = Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood, confidence=0.7)
        if meant != clean and not pending and not (heard.robot_steps or heard.human_steps):
            heard = self._corrected(clean, meant, next_step, mood) or heard
        return heard, clean, meant, pending

    def _heard(self, meant: str, pending: tuple[int, ...], next_step: int, mood: float) -> Parse:
        """The clauses' reading of ``meant``, weighed against its answer's cues."""
        return self._answer(
            meant, self._read(meant, pending, next_step, mood), pending, next_step, mood
        )

    def _turned_round(
        self, clean: str, meant: str, pending: tuple[int, ...], next_step: int, mood: float
    ) -> Parse | None:
        """ "I'll do the wheels, you do the tray. No wait, other way round.": the split said
        before the correction, its sides swapped (``None`` when there is none)."""
        if meant == clean:  # no word of correction: a last sentence alone may turn it
            # ("You do the tissue, I'll do the car. Other way round, actually.")
            end = max(clean.rstrip(".!?; ").rfind(mark) for mark in ".!?;") + 1
            if not end or not _OTHER_WAY.match(clean[end:].lstrip()):
                return None
            before = clean[:end]
        elif _OTHER_WAY.match(meant):
            before = cues.before_correction(clean)
        else:
            return None
        said = _SIDE_AFTER.sub(r"\1 \2", before)
        split = self._heard(said, pending, next_step, mood)
        if split.act is not HumanAct.PROPOSE_SPLIT:
            return None
        return replace(split, robot_steps=split.human_steps, human_steps=split.robot_steps)

    def cleaned(self, text: str) -> str:
        """``text`` as the rules and the act model read it: informal spelling undone,
        lower case, punctuation kept, a vague or misspelt thing's name made its own."""
        return self._respelled(cues.without_denials(_normalise(cues.informal(text[:2000]))))

    def _respelled(self, clean: str) -> str:
        """A line that names no thing, with a vague or misspelt name made the thing's own:
        "the hex thingy" is the hex drill bit, "the ribons" the ribbons (a word of one
        thing's names only, and a close spelling only for words of five letters or more)."""
        if not clean or _spans(self._entity_patterns, clean) or len(clean) > 200:
            return clean

        def name(i: int) -> str:
            return self._entities[i][1][-1]  # the shortest of its names

        def vague(m: re.Match[str]) -> str:
            owner = self._owned.get(m.group(1))
            return f"the {name(owner)}" if owner is not None else m.group(0)

        out = _VAGUE.sub(vague, clean)
        if out != clean:
            return out
        words = clean.split()
        if len(words) > 16:
            return clean
        for k, word in enumerate(words):
            bare = word.strip(",.;:!?")
            if len(bare) < 5 or bare in self._known:
                continue
            close = self._memo_close.get(bare, "")
            if close == "":
                found = difflib.get_close_matches(bare, self._owned, n=1, cutoff=0.85)
                close = self._memo_close[bare] = found[0] if found else None
                if len(self._memo_close) > 4096:
                    self._memo_close.clear()
            if close:
                words[k] = word.replace(bare, close)
        return " ".join(words)

    def _weighed(self, heard: Parse, clean: str, pending: tuple[int, ...], next_step: int) -> Parse:
        """The rules' reading, or the learned act model's when the rules found no
        commitment and the model is sure of one."""
        assert self.acts is not None
        # The rules read structure (negation, contrast, corrections) that a bag of words
        # cannot, and the model is sure of itself where they disagree (measured: letting it
        # doubt or overrule their commitments cost more right readings than it saved wrong
        # ones, docs/dialog.md). It fills the gaps they leave.
        if heard.act in _COMMITTING:
            return heard
        opinion, known = self._opinion(clean, pending)
        if opinion is None or known < KNOWN_WORDS:
            return heard
        best = HumanAct(max(opinion, key=opinion.__getitem__))
        if best not in _COMMITTING or opinion[best.value] < OVERRIDE_ABOVE:
            return heard
        other = self._as_act(best, heard, clean, pending, next_step)
        return heard if other is None else replace(other, confidence=opinion[best.value])

    def _opinion(
        self, clean: str, pending: tuple[int, ...]
    ) -> tuple[dict[str, float] | None, float]:
        """The act model's probability of each act, and the share of the line's words it
        knows; no opinion where it has no say: the task named as a whole is an instruction,
        not a step, and "can't you ...?" asks what a bag of words reads as a hand-back."""
        assert self.acts is not None
        if self._names_task(clean) or cues.challenges(clean):
            return None, 1.0
        feats = actmodel.features(self.masked(clean), actmodel.context(pending))
        return self.acts.probabilities(feats), self.acts.known(feats)

    def _candidates(
        self,
        heard: Parse,
        clean: str,
        meant: str,
        pending: tuple[int, ...],
        next_step: int,
    ) -> tuple[list[verifier.Candidate], verifier.Context]:
        """The rules' reading and the act model's first two acts (each with the steps the
        words give it), for the verifier to choose among."""
        assert self.acts is not None
        cands = [
            verifier.Candidate(
                heard.act, heard.robot_steps, heard.human_steps, "rules", heard.confidence
            )
        ]
        opinion, known = self._opinion(clean, pending)
        # a split or a request the rules read from who does what in each clause stands
        # alone: on the calib lines no other act the model proposed against a split was
        # right (0 of 123), and a request is the robot's to answer, not to doubt
        if opinion is not None and heard.act not in _BY_ROLES:
            ranked = sorted(opinion, key=opinion.__getitem__, reverse=True)
            for rank, name in enumerate(ranked[:2], 1):
                act = HumanAct(name)
                if act is heard.act:
                    continue
                if act is HumanAct.QUESTION and not _ASKS.search(clean):
                    continue  # no question mark and no question's first word: no question
                alt = (
                    self._as_act(act, heard, clean, pending, next_step)
                    if act in _COMMITTING
                    else Parse(act)
                )
                if alt is not None:
                    cands.append(
                        verifier.Candidate(
                            alt.act, alt.robot_steps, alt.human_steps, f"model{rank}"
                        )
                    )
        doers = [doer for _, doer in self._clauses(self._tokenise(meant))]
        roles = frozenset(d.name.lower() if d is not None else "none" for d in doers)
        polarity = cues.polarity(meant)[0].name.lower() if pending else "none"
        ctx = verifier.Context(
            clean, pending, opinion, known, meant != clean, heard.act, roles, len(doers), polarity
        )
        return cands, ctx

    def _verified(
        self, heard: Parse, cands: list[verifier.Candidate], ctx: verifier.Context
    ) -> Parse:
        """The candidate the verifier scores highest (the rules' on a tie), with that score
        as its confidence."""
        assert self.verifier is not None
        scored = [
            (self.verifier.probability(verifier.signals(c, ctx)), -k) for k, c in enumerate(cands)
        ]
        p, k = max(scored)
        best = cands[-k]
        if best.source == "rules":
            return replace(heard, confidence=p)
        return Parse(best.act, best.robot_steps, best.human_steps, heard.sentiment, p)

    def _as_act(
        self, act: HumanAct, heard: Parse, clean: str, pending: tuple[int, ...], next_step: int
    ) -> Parse | None:
        """The committing ``act`` with the steps the words give it, or ``None`` if they give
        it none."""
        mood = heard.sentiment
        robot, human, _ = self._sides(clean, pending, next_step)
        named = tuple(sorted(robot | human | set(heard.robot_steps) | set(heard.human_steps)))
        if act is HumanAct.ACCEPT and pending:
            part = set(named) & set(pending)
            if part and part < set(pending) and _ONLY.search(clean) and not _WHOLE.search(clean):
                # "just the tray for now, ta", "window only": what is named and no more
                return Parse(act, human_steps=tuple(sorted(part)), sentiment=mood)
            return Parse(act, human_steps=pending, sentiment=mood)
        if act is HumanAct.REJECT and pending:
            if cues.hands_back(clean) or _YOU_DO.search(clean):
                return Parse(act, robot_steps=pending, sentiment=mood)
            return Parse(act, human_steps=pending, sentiment=mood)
        if act is HumanAct.REQUEST_ROBOT and (named or pending):
            return Parse(act, robot_steps=named or pending, sentiment=mood)
        if act is HumanAct.VOLUNTEER and named:
            return Parse(act, human_steps=named, sentiment=mood)
        if act is HumanAct.PROPOSE_SPLIT and robot and human:
            return Parse(act, tuple(sorted(robot)), tuple(sorted(human)), mood)
        return None

    def _substituted(self, said: str, meant: str) -> str | None:
        """ "Fetch me the scissors. Scratch that, the bowl.": a correction that names only a
        thing takes the place of the last thing named before it, in the earlier sentence."""
        meant = re.sub(r"^(?:i mean|i meant)\b[, ]*", "", meant)
        if _HUMAN_SUBJECT.search(meant) or _ROBOT_SUBJECT.search(meant):
            return None
        ordered = re.sub(r"\s*\bfirst\W*$", "", meant)  # "tray first": an order, no excuse
        if self._imperative(meant.strip()) or cues.polarity(ordered)[0] is not cues.Polarity.NONE:
            return None
        # "not the package, the bowl": the last thing named is the one meant
        replacement = re.sub(r"^(?:no,? )?not (?:the |that |this )?[a-z ]+?,\s*", "", meant)
        replacement = re.sub(r"\bi mean\b|\bi meant\b", "", replacement).strip(" ,.!?")
        if not _spans(self._entity_patterns, replacement):
            return None
        before = cues.before_correction(said)
        if before != said and _BARE_MENTION.match(self._tokenise(before.strip(" ,.;:!?"))):
            # "Grab the scissors. Hang on, the bowl, I meant the bowl.": a correction said
            # twice puts right what came before the first
            earlier = cues.until_last_correction(said)
            first = cues.after_correction(earlier)
            if first != earlier:
                return self._substituted(earlier, first)
        several = self._named_spans(before) if _ONLY.search(meant) else []
        if len(several) >= 2 or (several and _ALL_OF_THEM.search(before)):
            # "I'll do both. Well, just the car.": it narrows all that was named (with
            # the piece that says "just", not a remark after it: "..., the tape's fiddly")
            start, end = several[0][0], several[-1][1]
            narrowed = next(p for p in re.split(r"[,.;!?]", replacement) if _ONLY.search(p))
            return f"{before[:start]}{narrowed.strip()}{before[end:]}".strip()
        last = self._last_named(before, self._entity_patterns, self._abstract_patterns)
        if last is None:
            return None
        start, end = last
        return f"{before[:start]}{replacement}{before[end:]}".strip()

    def _named_spans(self, text: str) -> list[tuple[int, int]]:
        """Where ``text`` names things or steps, or all of them ("both", "everything")."""
        spans = [
            (a, b)
            for group in (self._entity_patterns, self._abstract_patterns)
            for a, b, _ in _spans(group, text)
        ]
        spans += [m.span() for m in _ALL_OF_THEM.finditer(text)]
        return sorted(spans)

    @staticmethod
    def _last_named(text: str, *patterns: Sequence[Gated | None]) -> tuple[int, int] | None:
        """Where the last (and, of those ending together, longest) mention in ``text`` is."""
        spans = [span for group in patterns for span in _spans(group, text)]
        if not spans:
            return None
        start, end, _ = max(spans, key=lambda x: (x[1], x[1] - x[0]))
        return start, end

    def _started(self, text: str, pending: tuple[int, ...]) -> tuple[int, ...]:
        """The pending steps a line opening on the "-ing" of their verb says are under way
        ("Pouring. Stand back.", "Swapping the bit."), or none."""
        opened = _GERUND.match(text)
        if opened is None:
            return ()
        word = opened.group(1)
        stems = {word[:-3], word[:-3] + "e", word[:-4]}  # pour-ing, tap-ing, swapp-ing
        return tuple(
            s
            for s in pending
            if stems & _VERB_SETS.get(self.task.steps[s].primitive.skill, _NO_VERBS)
        )

    def _referred(self, said: str, meant: str) -> str | None:
        """ "I'll bring the scissors. Actually, no, you bring them.": a correction that names
        no thing means, by "it" or "them", the last thing named before it."""
        pronoun = _REFERRING.search(meant)
        if pronoun is None:
            return None
        # a thing the correction names after the pronoun is another's ("no wait, you bring
        # it, I'll get the bag": "it" is still the bowl); one named before it is what it means
        named = _spans(self._entity_patterns, meant)
        if any(start < pronoun.start() for start, _, _ in named):
            return None
        before = cues.before_correction(said)
        last = self._last_named(before, self._entity_patterns)
        if last is None:
            return None
        start, end = last
        if named and before[start:end] in meant:
            return None  # "I'll get the bag. No, you get it, I'll take the bag": not the same
        return f"{meant[: pronoun.start()]}{before[start:end]}{meant[pronoun.end() :]}"

    def _corrected(self, said: str, meant: str, next_step: int, mood: float) -> Parse | None:
        """ "You bring the drill. Actually, forget it, I'll grab it myself.": the steps named
        before the correction, to whoever the words after it give them."""
        robot, human, _ = self._sides(said, (), next_step)
        named = tuple(sorted(robot | human))
        if not named:
            return None
        if _HUMAN_SUBJECT.search(meant) or _HUMAN_ANYWHERE.search(meant) or "myself" in meant:
            return Parse(HumanAct.VOLUNTEER, human_steps=named, sentiment=mood, confidence=0.7)
        if _ROBOT_SUBJECT.search(meant):
            return Parse(HumanAct.REQUEST_ROBOT, robot_steps=named, sentiment=mood, confidence=0.7)
        return None

    def _answer(
        self, text: str, base: Parse, pending: tuple[int, ...], next_step: int, mood: float
    ) -> Parse:
        """The reading of clauses and steps (``base``), weighed against the answer's cues."""
        positional = (
            self._positional(text, pending, mood)
            or self._all_but(text, pending, mood)
            or self._kept_off(text, pending, next_step, mood)
        )
        if positional is not None:
            return positional
        answer, sure = cues.polarity(text)
        if cues.is_question(text) and not cues.rhetorical(text):
            return Parse(HumanAct.QUESTION, sentiment=mood, confidence=0.8)
        if cues.says_missing(text) and not cues.robot_does(text):  # "can't find it anywhere"
            return Parse(HumanAct.INFORM, sentiment=mood, confidence=0.8)
        if (
            cues.reports_done(text)
            and not _HUMAN_ANYWHERE.search(text)
            and base.act in (HumanAct.VOLUNTEER, HumanAct.ACCEPT, HumanAct.INFORM, HumanAct.OTHER)
        ) or cues.names_done(text):  # "Done, the hex bit is in.", "Pour complete."
            return Parse(HumanAct.INFORM, sentiment=mood, confidence=0.8)
        if base.act is HumanAct.INFORM and (
            cues.reports_failure(text) or _FAULTY.search(self._tokenise(text))
        ):
            return base  # "the bit won't go in", "the bit's stuck": how it went, not an answer
        if (
            pending
            and base.act in (HumanAct.INFORM, HumanAct.OTHER)
            and answer is not cues.Polarity.NO
        ):
            started = self._started(text, pending)
            if started:  # "Pouring. Stand back.", "folding it now": at it, as asked
                return Parse(HumanAct.ACCEPT, human_steps=started, sentiment=mood, confidence=0.75)
        gives_more = bool(set(base.human_steps) - set(pending))
        # "just the tray", "Drill. Not wheels.": things named, some of them turned down
        only = base.act in (HumanAct.INFORM, HumanAct.OTHER) and bool(
            _ONLY.search(text) or _PART.search(text)
        )
        if len(pending) > 1 and (
            answer is not cues.Polarity.NONE
            or base.act in (HumanAct.ACCEPT, HumanAct.REJECT)
            or only
        ):
            agreed, refused, robot = self._partial(text, pending, next_step)
            # "I'll take the package; the rest is yours", "just the tray, my hands are full"
            mine = (set(base.human_steps) & agreed) or (
                agreed if only or _ONLY.search(text) else set()
            )
            if answer is cues.Polarity.NO and not cues.agrees_somewhere(text) and not mine:
                agreed = set()  # "I heard you the first time, and sorry, but no."
            narrowed = (
                refused
                or robot
                or _PART.search(text)
                or not _WHOLE_ASK.search(self._tokenise(text))
            )
            if agreed and narrowed and agreed < set(pending):
                if robot:  # "I'll open it, but you pour"
                    return Parse(
                        HumanAct.PROPOSE_SPLIT,
                        tuple(sorted(robot)),
                        tuple(sorted(agreed)),
                        mood,
                        0.75,
                    )
                return Parse(
                    HumanAct.ACCEPT,
                    human_steps=tuple(sorted(agreed)),
                    sentiment=mood,
                    confidence=0.75,
                )
            if (
                not agreed
                and not robot
                and refused
                and refused < set(pending)
                and not _ANY_OF.search(text)
            ):
                # "the wheels are too heavy for me, I won't carry those": that part refused,
                # nothing said of the rest
                return Parse(
                    HumanAct.REJECT,
                    human_steps=tuple(sorted(refused)),
                    sentiment=mood,
                    confidence=0.75,
                )
        if base.act is HumanAct.PROPOSE_SPLIT and _IF_YOU.search(text) and base.human_steps:
            return replace(base, confidence=0.75)  # "I'll cut it, only if you get the scissors"
        if pending and _IF_YOU.search(text) and base.robot_steps and not base.human_steps:
            condition = tuple(s for s in base.robot_steps if s not in pending)
            if condition:  # "only if you get the ribbons": a split, on a condition
                asked = tuple(sorted(pending))
                return Parse(HumanAct.PROPOSE_SPLIT, condition, asked, mood, 0.75)
        if base.act is HumanAct.REQUEST_ROBOT and _THE_REST.search(text):
            rest = tuple(
                s for s in range(next_step, len(self.task.steps)) if s not in base.robot_steps
            )
            if rest:  # "you do the tissue, I'll do everything else"
                return Parse(HumanAct.PROPOSE_SPLIT, base.robot_steps, rest, mood, 0.75)
        handing = _YOU_DO.search(text) or _CAN_YOU_THEM.search(text)
        takes = base.human_steps if base.act is not HumanAct.REJECT else ()  # not refused ones
        if pending and handing and answer is not cues.Polarity.YES and not takes:
            return Parse(HumanAct.REJECT, robot_steps=pending, sentiment=mood, confidence=0.7)
        offered = base.human_steps if base.act is not HumanAct.REJECT else ()
        handed = cues.hands_back(text) or (
            cues.robot_does(text) and answer is cues.Polarity.NO and not offered
        )
        if (
            pending
            and base.act is HumanAct.REQUEST_ROBOT
            and set(base.robot_steps) == set(pending)
            and (answer is not cues.Polarity.YES or cues.hands_back(text))
        ):  # asked to fold it, "you fold it", "sure, sure, fetch it yourself": handed back
            return Parse(HumanAct.REJECT, robot_steps=pending, sentiment=mood, confidence=0.75)
        if (
            pending
            and handed
            and answer is not cues.Polarity.YES
            and (not offered or (answer is cues.Polarity.NO and set(offered) <= set(pending)))
        ):
            # "you do it": refused, and handed to the robot
            return Parse(HumanAct.REJECT, robot_steps=pending, sentiment=mood, confidence=0.85)
        if base.act is HumanAct.REJECT and base.robot_steps and answer is not cues.Polarity.YES:
            return replace(base, confidence=0.8)  # the rules' refusal that hands a step back
        if pending and answer is cues.Polarity.NO:
            if base.act in (HumanAct.PROPOSE_SPLIT, HumanAct.VOLUNTEER) and gives_more:
                return replace(base, confidence=0.7)  # "no, but I'll bring the bowl"
            return Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood, confidence=sure)
        if pending and answer is cues.Polarity.YES:
            if base.act is HumanAct.PROPOSE_SPLIT:
                return replace(base, confidence=min(sure, 0.8))
            named = set(base.human_steps)
            if named and named < set(pending) and _PART.search(text):
                # "yes, but just the seats": only the part named
                return Parse(
                    HumanAct.ACCEPT,
                    human_steps=tuple(sorted(named)),
                    sentiment=mood,
                    confidence=0.8,
                )
            return Parse(HumanAct.ACCEPT, human_steps=pending, sentiment=mood, confidence=sure)
        fetch_for_me = _FOR_ME.search(text) or _FOR_ME_LATER.search(text)
        if pending and base.act is HumanAct.REQUEST_ROBOT and fetch_for_me:
            rest = tuple(sorted(s for s in pending if s not in base.robot_steps))
            if rest:  # "pass me the scissors": you fetch them, I cut
                return Parse(HumanAct.PROPOSE_SPLIT, base.robot_steps, rest, mood, 0.75)
        if cues.reports_done(text) and base.act in (
            HumanAct.VOLUNTEER,
            HumanAct.ACCEPT,
            HumanAct.INFORM,
            HumanAct.OTHER,
        ):
            return Parse(HumanAct.INFORM, sentiment=mood, confidence=0.8)
        asking = cues.is_question(text) or (
            text.strip().endswith("?")
            and not cues.exclaims(text)
            and base.act in (HumanAct.OTHER, HumanAct.INFORM)
            and not cues.reports_failure(text)
            and not _REQUEST_CUE.search(text)
        )
        wh = _WH.match(text.strip())
        if asking and (base.act not in (HumanAct.PROPOSE_SPLIT, HumanAct.REQUEST_ROBOT) or wh):
            return Parse(HumanAct.QUESTION, sentiment=mood, confidence=0.8)
        if base.act is HumanAct.OTHER and not pending and _CHAT.search(text):
            return Parse(HumanAct.SMALLTALK, sentiment=mood, confidence=0.7)
        if (
            base.act in (HumanAct.OTHER, HumanAct.INFORM)
            and answer is cues.Polarity.NONE
            and not text.rstrip().endswith("?")
            and not self._names_task(text)
            and not text.startswith("let us")
            and not _STATE.search(self._tokenise(text))  # "the ribbon's wrapped, grand job"
            and cues.chats(text, mood)
        ):  # "what a lovely bowl", "that drill is so loud", "great teamwork!"
            return Parse(HumanAct.SMALLTALK, sentiment=mood, confidence=0.7)
        return base

    def _kept_off(
        self, text: str, pending: tuple[int, ...], next_step: int, mood: float
    ) -> Parse | None:
        """ "Don't bother with the wheels, I'll get them.", "I'd rather you didn't pour it.
        I'll do it.": the steps the robot is told to keep off, taken on by the speaker."""
        off = _KEEP_OFF.match(text)
        if off is None or not _TAKE_IT_ON.search(text, off.end()):
            return None
        floor = min((*pending, next_step))
        steps = tuple(sorted(self._named(self._tokenise(off.group("clause")), floor, pending)))
        if not steps:
            return None
        if pending and set(steps) <= set(pending):
            return Parse(HumanAct.ACCEPT, human_steps=steps, sentiment=mood, confidence=0.75)
        return Parse(HumanAct.VOLUNTEER, human_steps=steps, sentiment=mood, confidence=0.75)

    def _all_but(self, text: str, pending: tuple[int, ...], mood: float) -> Parse | None:
        """ "All but the lid.", "I'll bring everything but the parcel.": the pending steps
        but those the things after the "but" name; handed to the robot when the rest of the
        line gives it them ("everything except the bow, that's yours")."""
        found = _ALL_BUT_NAMED.match(text)
        if found is None or len(pending) < 2:
            return None
        left_out = self._named(self._tokenise(found.group("named")), min(pending), pending)
        left_out &= set(pending)
        kept = tuple(s for s in pending if s not in left_out)
        if not left_out or not kept:
            return None
        rest = text[found.end() :]
        if _ROBOT_SUBJECT.search(rest) and not _HUMAN_SUBJECT.search(rest):
            return Parse(HumanAct.PROPOSE_SPLIT, tuple(sorted(left_out)), kept, mood, 0.75)
        return Parse(HumanAct.ACCEPT, human_steps=kept, sentiment=mood, confidence=0.75)

    def _positional(self, text: str, pending: tuple[int, ...], mood: float) -> Parse | None:
        """ "The first two, yes.", "The former, yes; the latter, you.", "All but the last.":
        pending steps picked out by their place in the request, piece by piece."""
        if len(pending) < 2 or cues.is_question(text) or cues.picks(text, pending) is None:
            return None
        if _ALL_BUT.match(text):  # "All but the last.": one piece, whatever its "but"
            kept = cues.picks(text, pending) or ()
            return Parse(
                HumanAct.ACCEPT, human_steps=tuple(sorted(kept)), sentiment=mood, confidence=0.75
            )
        human: list[int] = []
        robot: list[int] = []
        refused: list[int] = []
        others: list[str] = []
        pieces: list[str] = []
        for piece in _PIECES.split(text):
            if not piece.strip():
                continue
            if (  # "first and third, yes", "the first, you": a bare answer after a comma
                pieces  # answers the pick before it
                and len(piece.split()) <= 2
                and cues.picks(piece, pending) is None
                and cues.picks(pieces[-1], pending) is not None
                and cues.polarity(pieces[-1])[0] is cues.Polarity.NONE
            ):
                pieces[-1] = f"{pieces[-1]}, {piece.strip()}"
            else:
                pieces.append(piece)
        for piece in pieces:
            if cues.other_one(piece):
                others.append(piece)
                continue
            chosen = cues.picks(piece, pending)
            if not chosen:
                continue
            answer, _ = cues.polarity(piece)
            if _ROBOT_SUBJECT.search(piece) and not _HUMAN_SUBJECT.search(piece):
                robot.extend(chosen)
            elif answer is cues.Polarity.NO or _NEGATIVE.search(piece.strip()):  # "Not the first."
                refused.extend(chosen)
            else:
                human.extend(chosen)
        for piece in others:
            rest = [s for s in pending if s not in (*human, *robot, *refused)]
            if _ROBOT_SUBJECT.search(piece) and not _HUMAN_SUBJECT.search(piece):
                robot.extend(rest)
            elif cues.polarity(piece)[0] is cues.Polarity.NO:
                refused.extend(rest)
            else:
                human.extend(rest)
        human = [s for s in dict.fromkeys(human) if s not in robot and s not in refused]
        if robot and human:
            return Parse(
                HumanAct.PROPOSE_SPLIT, tuple(sorted(robot)), tuple(sorted(human)), mood, 0.75
            )
        if human:
            return Parse(
                HumanAct.ACCEPT, human_steps=tuple(sorted(human)), sentiment=mood, confidence=0.75
            )
        if robot:
            return Parse(
                HumanAct.REJECT, robot_steps=tuple(sorted(robot)), sentiment=mood, confidence=0.7
            )
        if refused:
            kept = tuple(s for s in pending if s not in refused)
            if kept and cues.polarity(text)[0] is not cues.Polarity.NO:
                return Parse(HumanAct.ACCEPT, human_steps=kept, sentiment=mood, confidence=0.6)
            return Parse(
                HumanAct.REJECT, human_steps=tuple(sorted(refused)), sentiment=mood, confidence=0.6
            )
        return None

    def _read(self, clean: str, pending: tuple[int, ...], next_step: int, mood: float) -> Parse:
        """Clauses, who acts in each and the steps they name, into one act."""
        # The human may already have done what it agrees to (it acts within the same
        # environment step), so the pending request's steps stay in view.
        next_step = min((*pending, next_step))
        negative = bool(_NEGATIVE.search(clean))
        accepting = bool(_ACCEPT.search(clean)) and not negative
        robot_set, human_set, mentioned = self._sides(clean, pending, next_step)
        robot, human = sorted(robot_set), sorted(human_set)
        reporting = (bool(_INFORM.search(clean)) and not _REQUEST_CUE.search(clean)) or (
            cues.reports_failure(clean)
        )
        if not robot and not human and _STATE.search(self._tokenise(clean)):
            reporting = reporting or not _REQUEST_CUE.search(clean)  # "Flap's done."
        if reporting and not human and not (pending and accepting):
            return Parse(HumanAct.INFORM, sentiment=mood)  # "you failed at the box flap"
        if self._names_task(clean) and not pending:
            return Parse(HumanAct.OTHER, sentiment=mood)  # the task itself: an instruction
        if pending and _REFUSE.search(clean) and not human:
            if robot and set(robot) <= set(pending):  # "Bring it to me, I'm not getting up."
                return Parse(HumanAct.REJECT, robot_steps=tuple(robot), sentiment=mood)
            return Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood)
        if robot and human:
            return Parse(HumanAct.PROPOSE_SPLIT, tuple(robot), tuple(human), mood)
        if pending and negative and (not human) and (not robot or set(robot) <= set(pending)):
            if robot:  # "Pass me the bag, I'd rather stay put.": handed back
                return Parse(HumanAct.REJECT, robot_steps=tuple(robot), sentiment=mood)
            return Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood)
        if human:
            if pending and (set(human) <= set(pending) or set(pending) <= set(human)):
                # agreeing to what was asked, perhaps naming its whole abstract step
                return Parse(HumanAct.ACCEPT, human_steps=pending, sentiment=mood)
            return Parse(HumanAct.VOLUNTEER, human_steps=tuple(human), sentiment=mood)
        if robot:
            return Parse(HumanAct.REQUEST_ROBOT, robot_steps=tuple(robot), sentiment=mood)
        if not pending and not human and re.search(r"\bplease\b", clean):
            asked = [  # "Cheers for the tray, now the wheels, please.": a thing, asked for
                s
                for clause, _ in self._clauses(self._tokenise(clean))
                if _BARE_MENTION.match(_strip_fillers(clause))
                for s in self._steps(clause, next_step, ())[0]
            ]
            if asked:
                return Parse(HumanAct.REQUEST_ROBOT, robot_steps=tuple(asked), sentiment=mood)
        if (
            not mentioned
            and not pending
            and next_step < len(self.task.steps)
            and self.task.steps[next_step].primitive.skill == "pickplace"
            and _FETCH_UNNAMED.match(clean)
        ):  # a guess, and said to be one
            return Parse(HumanAct.REQUEST_ROBOT, (next_step,), sentiment=mood, confidence=0.6)
        if pending and accepting:
            return Parse(HumanAct.ACCEPT, human_steps=pending, sentiment=mood)
        if pending and negative:
            return Parse(HumanAct.REJECT, human_steps=pending, sentiment=mood)
        if _INFORM.search(clean) or (mentioned and not _SMALLTALK.search(clean)):
            return Parse(HumanAct.INFORM, sentiment=mood)
        if _SMALLTALK.search(clean):
            return Parse(HumanAct.SMALLTALK, sentiment=mood)
        return Parse(HumanAct.OTHER, sentiment=mood)

    def _sides(
        self, clean: str, pending: tuple[int, ...], next_step: int
    ) -> tuple[set[int], set[int], bool]:
        """The steps the clauses give the robot and the person, and whether any were named."""
        robot, human, mentioned = self._memo_sides.get(
            (clean, pending, next_step), lambda: self._sides_of(clean, pending, next_step)
        )
        return set(robot), set(human), mentioned  # copies: callers add to them

    def _sides_of(
        self, clean: str, pending: tuple[int, ...], next_step: int
    ) -> tuple[frozenset[int], frozenset[int], bool]:
        # Steps named through an abstract step are "soft": in a split, the low-level steps
        # the other side names explicitly are taken out of them.
        hard: dict[Agent, set[int]] = {Agent.ROBOT: set(), Agent.HUMAN: set()}
        soft: dict[Agent, set[int]] = {Agent.ROBOT: set(), Agent.HUMAN: set()}
        mentioned = False
        last: list[int] = []  # the steps the previous clause named ("don't bring it, I'll do it")
        rest: Agent | None = None  # who takes "the rest", once the other clauses are read
        other_asked: Agent | None = None  # who takes "the other two" of the steps asked
        last_agent: Agent | None = None  # who the previous clause with a doer gave steps to
        last_given: list[int] = []
        last_words: set[str] = set()
        for clause, agent in self._clauses(self._tokenise(clean)):
            if (
                _THE_REST.search(clause)
                and agent is not None
                and not _NEGATIVE.search(clause)
                and cues.polarity(clause)[0] is not cues.Polarity.NO  # "the rest can wait"
            ):
                rest, mentioned = agent, True
                continue
            if (
                pending
                and agent is not None
                and _THE_OTHER_ASKED.search(clause)
                and not _NEGATIVE.search(clause)
            ):
                other_asked, mentioned = agent, True
                continue
            if _STATE.search(clause) and not _REQUEST_CUE.search(clause):
                # "the bowl and package are out already": how things are, no step; but
                # what it names is what an "it" after it means ("..., could you get it?")
                explicit, whole = self._steps(clause, next_step, pending or last)
                last = explicit + whole or last
                continue
            explicit, whole = self._steps(clause, next_step, pending or last)
            words = set(clause.split())
            if (
                agent is Agent.HUMAN
                and last_agent is Agent.ROBOT
                # "..., I'll put them on the car": a thing named that gives no step of its own
                and ("@" not in clause or (set(explicit) == set(last_given) and not whole))
                and words & {"it", "them", "em"}
                and (not explicit or set(explicit) == set(last_given))
                and not _ALL_VERBS & words & last_words
            ):  # "bring the wheels, I'll put them on": the thing's next step, not the same
                explicit = self._after(last_given, words) or explicit
            if not explicit and not whole:
                continue
            mentioned = True
            last = explicit + whole
            if agent is None:
                continue
            if _NEGATIVE.search(clause):
                last_agent = None
                continue  # "don't bring the bowl", "I won't": not a commitment
            last_agent, last_given, last_words = agent, explicit, set(clause.split())
            hard[agent].update(explicit)
            soft[agent].update(whole)
        robot_set = hard[Agent.ROBOT] | (soft[Agent.ROBOT] - hard[Agent.HUMAN])
        human_set = (hard[Agent.HUMAN] | (soft[Agent.HUMAN] - hard[Agent.ROBOT])) - robot_set
        if other_asked is not None and (robot_set or human_set):
            (robot_set if other_asked is Agent.ROBOT else human_set).update(
                set(pending) - robot_set - human_set
            )
        if rest is not None and (robot_set or human_set):  # "you fold it, I'll do the rest"
            others = set(range(next_step, len(self.task.steps))) - robot_set - human_set
            (robot_set if rest is Agent.ROBOT else human_set).update(others)
        return frozenset(robot_set), frozenset(human_set), mentioned

    def _partial(
        self, text: str, pending: tuple[int, ...], next_step: int
    ) -> tuple[set[int], set[int], set[int]]:
        """Piece by piece ("Cutting, okay. Pouring, no."; "I'll open it, but you pour"): the
        pending steps agreed to, refused, and handed to the robot."""
        agreed: set[int] = set()
        refused: set[int] = set()
        robot: set[int] = set()
        floor = min((*pending, next_step))
        last: set[int] | None = None  # where the piece before put its steps
        bare: set[int] = set()
        grumbled: set[int] = set()  # named in a piece that only speaks ill of them
        rest_refused = False
        for piece in _answer_pieces(text):
            answer, _ = cues.polarity(piece)
            named_robot, named_human, _ = self._sides(piece, pending, floor)
            tokens = self._tokenise(piece)
            named = set()
            denied = set()  # what a clause that says no names
            mentioned = set()  # what a clause that only names things names ("for the car")
            affirms = False  # a clause of the speaker's own that says no "no"
            for clause, agent in self._clauses(tokens):
                names = self._named(clause, floor, ())
                named |= names
                bare_clause = len(_MENTION_WORDS.sub(" ", clause).split()) <= 1
                if bare_clause:
                    mentioned |= names
                said = cues.polarity(clause)[0]
                if said is cues.Polarity.NO or (
                    said is not cues.Polarity.YES
                    and (_NOT.search(clause) or _NEGATIVE.search(clause))
                ):
                    denied |= self._named(clause, floor, pending)  # "fetch them"
                elif agent is Agent.HUMAN and not bare_clause:
                    affirms = True
            named &= set(pending)
            kept = (named_human & set(pending)) - denied  # what the speaker still takes on
            negated = answer is cues.Polarity.NO or (
                answer is not cues.Polarity.YES  # "i do not mind cutting": a yes
                and bool(_NEGATIVE.search(piece) or _NOT.search(piece))
            )
            mine = (named_human | named) & set(pending)
            if last is not None and named and _ELLIPSIS.match(tokens.strip(" ,")):
                last |= named  # "I won't bring the tray, the drill or the wheels"
            elif negated and not mine and last is agreed and bare:
                refused |= bare  # "The bit, both things, not."
                agreed -= bare
                last = refused
            elif negated:
                # a clause of the piece that commits the speaker stands ("the tray and
                # wheels I get, the drill I cannot lift"): only the rest is refused; a
                # thing only named takes the piece's no ("for the car, I'm not so sure")
                if not affirms:
                    kept -= mentioned
                if not kept and named and _ONLY.search(tokens):
                    kept = named - denied  # "just the tray, my hands are full": the excuse
                    # is the rest's
                agreed |= kept
                if _ROBOT_SUBJECT.search(piece):  # "only if you fetch the scissors"
                    robot |= named_robot & set(pending)
                # "..., but I won't go searching for it": the step its verb narrows "it" to
                narrowed = denied & set(pending) if denied & set(pending) < set(pending) else set()
                refused |= (named or narrowed) - kept - robot
                if not named and not narrowed and agreed and last is agreed:
                    rest_refused = True  # "I'll wrap. Taping is out of scope for me."
                last = refused
            elif answer is cues.Polarity.YES and mine:  # "Wrap: yes." ("wrap" is no order)
                agreed |= mine
                last = agreed
            elif named_robot & set(pending):
                robot |= named_robot & set(pending)
                last = robot
            elif picked := self._only_first(tokens, floor, pending):
                agreed |= picked  # "just the window, the baby's awake": the rest a remark
                last = agreed
            elif mine and last is agreed and _AS_WELL.search(piece):
                agreed |= mine  # "Just the window, I think. Oh, go on, the seats as well."
            elif mine and answer is cues.Polarity.NONE and self._grumbles(tokens, piece):
                grumbled |= mine  # "..., but the tape, I always mess up the tape"
            elif mine and (named_human or len(_MENTION_WORDS.sub(" ", tokens).split()) <= 1):
                agreed |= mine
                last = agreed
            # steps named with no answer and nobody acting, which a following "not" may
            # refuse ("The bit, both things, not."; not "I'll get it, but cutting's not ...")
            unowned = not named_human and not named_robot
            bare = mine if answer is cues.Polarity.NONE and not negated and unowned else set()
        if grumbled - agreed and agreed - grumbled:  # another thing was taken on: not these
            refused |= grumbled - agreed
        else:
            agreed |= grumbled  # the answer's only things: read as any other piece is
        if rest_refused:
            refused |= set(pending) - agreed - robot
        return agreed - refused - robot, refused, robot

    def _grumbles(self, tokens: str, piece: str) -> bool:
        """A piece that says something bad of what it names and takes nothing on ("but
        the tape, I always mess up the tape", "cutting I'm scared"): beside a piece that
        takes another thing on, it leaves these out."""
        if _TAKES_ON_SELF.search(tokens) or any(word in _ALL_VERBS for word in tokens.split()):
            return False
        return _compound(piece) <= GRUMBLE_BELOW  # the dearest test last

    def _only_first(self, tokens: str, floor: int, pending: tuple[int, ...]) -> set[int]:
        """The pending steps a piece opening on "just the X" or "only the X" picks out."""
        clauses = self._clauses(tokens)
        if not clauses or not _ONLY_MENTION.match(clauses[0][0]):
            return set()
        return self._named(clauses[0][0], floor, ()) & set(pending)

    def masked(self, clean: str) -> str:
        """A normalised utterance with the things it names as ``thing`` and the abstract
        steps as ``step``: what the learned act model reads."""
        return re.sub(r"@e\d+", "thing", re.sub(r"@a\d+", "step", self._tokenise(clean)))

    # -- mentions -------------------------------------------------------------------------

    def _tokenise(self, clean: str) -> str:
        """Replace mentions of abstract steps (``@a3``) and things (``@e7``) by tokens.

        An abstract step's name or alias counts unless a longer mention of a thing runs past
        its end ("bring the parts tray" is the tray, not "bring the parts"). Tokens keep
        phrases such as "put on the window and seats" whole when clauses are split.
        """
        return self._memo_tokens.get(clean, lambda: self._tokenised(clean))

    def _tokenised(self, clean: str) -> str:
        clean = _A_BIT.sub("a little ", clean)  # "a bit tied up": no hex bit
        things = _spans(self._entity_patterns, clean)
        steps = _spans(self._abstract_patterns, clean)
        steps = [
            (a0, a1, a) for a0, a1, a in steps if not any(t0 < a1 < t1 for t0, t1, _ in things)
        ]
        out = _replace(clean, steps, "a")
        if steps:  # the things' places moved, and a step's name may have held one
            things = _spans(self._entity_patterns, out)
        out = _replace(out, things, "e")
        out = re.sub(r"\bthem\s+(@e\d+)", r"the \1", out)  # "grab them ribbons"
        return _ONLY_FOR_NOW.sub(r"\1", re.sub(r"\s+", " ", out).strip())

    # -- clauses and agents --------------------------------------------------------------

    def _clauses(self, clean: str) -> list[tuple[str, Agent | None]]:
        """Clauses with who acts in each (``None``: no one said)."""
        return list(self._memo_clauses.get(clean, lambda: tuple(self._clauses_of(clean))))

    @staticmethod
    def _lists_after(out: list[tuple[str, _Doer | None]], seps: list[str], i: int) -> bool:
        """Whether part ``i`` (joined by "and") goes on a list that a doer leads: back over
        the things named alone before it ("you, bowl and bag", "you bring the bowl and
        the bag and the scissors") to a part with a doer that names a thing or is one."""
        j = i - 1
        while (
            j > 0 and out[j][1] is None and _BARE_MENTION.match(out[j][0]) and seps[j] in _IN_A_LIST
        ):
            j -= 1
        part, doer = out[j]
        return doer is not None and ("@" in part or part in _DOER_WORDS)

    def _clauses_of(self, clean: str) -> list[tuple[str, Agent | None]]:
        parts: list[str] = []
        seps: list[str] = []  # what joins each part to the one before it ("and", ",", ". ")
        at, sep = 0, ""
        for m in _SPLIT.finditer(clean):
            if clean[at : m.start()].strip():
                parts.append(clean[at : m.start()])
                seps.append(sep.strip())
                sep = ""
            sep += m.group(0)
            at = m.end()
        if clean[at:].strip():
            parts.append(clean[at:])
            seps.append(sep.strip())
        joined = [s == "and" for s in seps]  # whether "and" joins a part to the one before it
        out: list[tuple[str, _Doer | None]] = []
        echo = _ECHO_ASK.match(clean)
        # the first part is the ask said back, and the next names the thing itself ("Tape? I
        # don't do tape."): the echo is no one's, whoever follows ("The bit? That's a job
        # for you": the next clause's)
        echoed = False
        for part in parts:
            part = part.strip()
            if echo and not out and part == echo.group(1):
                out.append((part, None))  # "Swap it? With these fingers?": the ask, echoed
                echoed = True
                continue
            if _MANNERS.match(part) and out:  # "..., if you don't mind": no one acts in it
                out.append((part, None))
                continue
            bare = _PRONOUN_ONLY.match(_strip_fillers(part)) is not None  # "that one": an answer
            owner = _WHOSE.match(part)
            addressed = _YOUR_THING.sub(" ", part)  # "fetch your drill": no robot acting
            if owner:  # "bowl me, bag you", "the package is for you"
                agent: _Doer | None = _Doer.HUMAN if owner.group(1) else _Doer.ROBOT
            elif _THING_PLEASE.match(part):
                agent = _Doer.ROBOT  # "drill please", "scissors, please"
            elif _UNDER_WAY.match(part):
                agent = _Doer.HUMAN  # "car's going in": the speaker is at it
            elif _FOR_ME.search(_JUDGED_FOR_ME.sub(" ", part)) or _LEAVE_TO_YOU.search(part):
                agent = _Doer.ROBOT  # "pass me the bowl", "I'll leave that to you"
            elif (
                bare
                or _HUMAN_SUBJECT.search(part)
                or _HUMAN_ANYWHERE.search(part)
                or (
                    _I_ACT.search(part)
                    and not _ROBOT_SUBJECT.search(addressed)
                    and not _QUESTION_LEAD.match(part)
                )
            ):
                agent = _Doer.HUMAN
            elif _ROBOT_SUBJECT.search(_YOU_NOT_DOING.sub(" ", addressed)):
                agent = _Doer.ROBOT
            elif self._imperative(part):
                agent = _Doer.ORDER
            else:
                agent = None
            out.append((part, agent))
        # A thing named alone before a clause that names none is that clause's object, in
        # any word order: "window I will fix, seats you do", "the car you put in".
        for i in range(len(out) - 1):
            (part, doer), (after, then) = out[i], out[i + 1]
            # "you fetch the bowl and the bag, I'll cut": the bag is the fetch's, in a list
            listed = i > 0 and joined[i] and self._lists_after(out, seps, i)
            # "I bring the bowl, the package, the scissors. Then you pour": a list ends with
            # its sentence, and the next sentence's doer is not its
            listed = listed or (
                i > 0
                and seps[i] in _IN_A_LIST
                and "@" in out[i - 1][0]
                and bool(_SENTENCE_END.search(seps[i + 1]))
            )
            if (
                doer is None
                and _BARE_MENTION.match(part)
                and not listed
                and then
                # "the paper and the car are yours", but not "just the bowl, the bag is yours"
                and ("@" not in after or (_WHOSE.match(after) and not _ONLY_MENTION.match(part)))
                # "window I will fix", not "bring the bowl and the bag and I'll open it"
                and not _OBJECT.search(after)
                and len(after.split()) <= 4
                and not _THE_REST.search(after)
            ):
                out[i] = (part, then)
        # "only the lid, you bring the ribbons": the part a speaker keeps, named alone beside
        # what they hand the robot
        if any(doer is _Doer.ROBOT for _, doer in out):
            out = [
                (part, _Doer.HUMAN if doer is None and _ONLY_MENTION.match(part) else doer)
                for part, doer in out
            ]
        # A clause without a subject belongs to its neighbours' speaker ("would you mind
        # doing this one: fold the flaps", "just cover the box, will you?").
        known = [a for _, a in out if a is not None]
        if not known:
            return [(part, None) for part, _ in out]
        filled: list[tuple[str, Agent | None]] = []
        last: Agent | None = None
        for part, doer in out:
            agent_now: Agent | None = None
            if doer is _Doer.ORDER:
                agent_now = last or Agent.ROBOT
            elif doer is not None:
                agent_now = doer.value
            last = agent_now or last
            filled.append((part, last))
        first = next((a for _, a in filled if a is not None), None)
        filled = [(part, agent or first) for part, agent in filled]
        thing = re.search(r"@[ae]\d+", filled[0][0]) if echoed else None
        if thing and len(filled) > 1 and thing.group(0) in filled[1][0]:
            return [(filled[0][0], None), *filled[1:]]
        return filled

    @staticmethod
    def _imperative(clause: str) -> bool:
        words = clause.split()
        while words and words[0] in (
            "please",
            "just",
            "go",
            "now",
            "at",
            "least",
            "kindly",
            "ok",
            "okay",
            "yo",
            "oi",
            "hey",
            "so",
            "then",
            "and",
        ):
            words = words[1:]
        if not words or words == ["pass"]:  # "Pass.": a no thanks, not "pass it"
            return False
        if words[0].startswith("@a"):  # abstract steps are named by verb phrases
            return True
        return words[0] in _ALL_VERBS or words[0] in (
            "do",
            "finish",
            "take",
        )

    # -- steps ---------------------------------------------------------------------------

    def _from(self, first: int) -> tuple[Step, ...]:
        """The task's steps from ``first`` on (made once for each ``first``)."""
        steps = self._memo_from.get(first)
        if steps is None:
            steps = self._memo_from[first] = tuple(s for s in self.task.steps if s.index >= first)
        return steps

    def _steps(
        self, clause: str, next_step: int, pending: Sequence[int]
    ) -> tuple[list[int], list[int]]:
        """The steps a clause means: those named one by one, and those of abstract steps
        named as a whole."""
        if _PRONOUN_ONLY.match(_strip_fillers(clause)) or _LEAVE_IT.search(clause):
            return list(pending), []  # "that one", "leave it to me": what was just named
        doing = _DOING_IT.search(clause)
        if doing and not pending and "@" not in clause and doing.group(1) in _GENERIC_DOING:
            return [next_step], []  # "ok, I'll do it" with nothing asked: the step at hand
        if doing and (pending or "@" in clause):
            verb = doing.group(1)
            narrowed = [
                s
                for s in pending
                if verb not in _GENERIC_DOING
                and verb in _VERBS.get(self.task.steps[s].primitive.skill, ())
            ]
            if narrowed or verb in _GENERIC_DOING or "@" in clause:
                if narrowed or len(pending) < 2:
                    return narrowed or list(pending), []  # "I'll open it": of cutting, pouring
                # "you go get it" of two steps asked: either, so the side that names one
                # explicitly keeps it ("I'll switch it if you go get it")
                return [], list(pending)
            # "you can pour it" when asked to cut: the step that verb names, not the one asked
            remaining = self._from(next_step)
            return self._by_verb(clause, remaining, ()) or list(pending), []
        remaining = self._from(next_step)
        if _EVERYTHING.search(clause):
            # "you fetch everything": every step of that kind; "everything": every step
            every = self._by_verb(clause, remaining, ()) or [s.index for s in remaining]
            cut = _BUT_FOR.search(clause)
            if cut is None:
                return every, []
            but = self._named(clause[cut.end() :], next_step, ())
            return [s for s in every if s not in but], []
        named = [int(a) for a in re.findall(r"@a(\d+)", clause)]
        whole = sorted({s.index for s in remaining if s.abstract in named})
        things = {self._entities[int(i)][0] for i in re.findall(r"@e(\d+)", clause)}
        chosen: list[int] = []
        if not things:
            return (self._by_verb(clause, remaining, pending) if not whole else []), whole
        words = set(clause.split())
        scores: dict[int, float] = {}
        for step in remaining:
            score = 0.0
            for i, arg in enumerate(step.primitive.args):
                if arg in things:
                    score += 2.0 if i == 0 else 1.0
            if score == 0.0:
                continue
            if words & _VERB_SETS.get(step.primitive.skill, _NO_VERBS):
                score += 1.5
            if step.primitive.skill in ("put_on", "cover") and _PUT_ON.search(clause):
                score += 1.0  # "I'll put the wheels on": fitting them, not bringing them
            if score >= 2.0:  # at least the thing the step handles, or two of its places
                # Ties: a step just asked about ("I'll take care of the scissors" when asked
                # to cut with them), then the nearest.
                asked = 0.01 if step.index in pending else 0.0
                scores[step.index] = score + asked - 0.001 * (step.index - next_step)
        if scores:
            chosen.append(max(scores, key=lambda s: scores[s]))
        return chosen, whole

    def _named(self, clause: str, next_step: int, pending: Sequence[int]) -> set[int]:
        """The steps :meth:`_steps` finds in ``clause``, named or whole, as one set."""
        explicit, whole = self._steps(clause, next_step, pending)
        return {*explicit, *whole}

    def _after(self, steps: Sequence[int], words: set[str]) -> list[int]:
        """The step after ``steps`` that handles the same thing, by a verb of ``words`` if
        one names it, else the first."""
        if not steps:
            return []
        primitives = [self.task.steps[s].primitive for s in steps]
        things = {p.args[0] for p in primitives if p.args}
        later = [t for t in self.task.steps[max(steps) + 1 :] if things & set(t.primitive.args)]
        named = [t for t in later if words & _VERB_SETS.get(t.primitive.skill, _NO_VERBS)]
        return [(named or later)[0].index] if later else []

    @staticmethod
    def _by_verb(clause: str, remaining: Sequence[Step], pending: Sequence[int]) -> list[int]:
        """Steps named by what is done, with no thing named ("you pour, I'll do the cutting",
        "all the fetching"): a verb (or its "-ing" noun) that only one kind of remaining step
        uses; fetching verbs only with "all" or "everything"."""
        words = {v for w in clause.split() for v in _verbs(w)}
        # "all the fetching", "everything", and "the fetching" (the work as a whole)
        every = bool(re.search(r"\b(?:all|everything|every)\b|\bthe [a-z]+ing\b", clause))
        skills = {s.primitive.skill for s in remaining}
        meant = [
            skill
            for skill in skills
            if words & _VERB_SETS.get(skill, _NO_VERBS)
            and not any(
                words & _VERB_SETS.get(skill, _NO_VERBS) <= _VERB_SETS.get(other, _NO_VERBS)
                for other in skills - {skill}
            )
        ]
        if len(meant) != 1:
            return []
        steps = [s.index for s in remaining if s.primitive.skill == meant[0]]
        if every:
            return steps
        asked = [s for s in steps if s in pending]
        if meant[0] == "pickplace":  # "you fetch, I'll wrap", "finding you do": the one
            # fetch asked, if one, by a verb whose doer is said ("give me a minute": none)
            return asked if len(asked) == 1 and _DOER_FETCHES.search(clause) else []
        return asked or steps[:1]


def _answer_pieces(text: str) -> list[str]:
    """The pieces of an answer, each read for its own yes or no: split at sentences, "but"
    and the commas of :data:`_ANSWER_PIECES`, and at a comma before the speaker's next "I
    will" after a clause of three words or more ("I'll not go for the ribbons, I'll do the
    lid"; not "drill, I can get")."""
    pieces = []
    for piece in _ANSWER_PIECES.split(text):
        at = 0
        for comma in _NEXT_I_WILL.finditer(piece):
            if len(piece[at : comma.start()].rsplit(",", 1)[-1].split()) >= 3:
                pieces.append(piece[at : comma.start()])
                at = comma.end()
        pieces.append(piece[at:])
    return [piece for piece in pieces if piece.strip()]


def _verbs(word: str) -> tuple[str, ...]:
    """The verbs a word may be: "cutting" -> "cut", "pouring" -> "pour", "tying" -> "tie",
    "fetches" -> "fetch", "taping" -> "tap" or "tape" (a silent "e" dropped)."""
    if word.endswith("ying") and len(word) >= 5:
        return (word[:-4] + "ie",)
    if word.endswith("ing") and len(word) > 5:
        stem = word[:-3]
        if len(stem) > 2 and stem[-1] == stem[-2]:  # cutting, wrapping, swapping
            return (stem[:-1],)
        return stem, stem + "e"  # pouring; taping, closing, placing
    if word.endswith("es") and word[:-2].endswith(("ch", "sh")):
        return (word[:-2],)
    return (word,)


@cache
def _analyser() -> object:
    """VADER's analyser, one per process: it is stateless, and reading its lexicon costs
    more than a whole offline episode (issue 19)."""
    from vaderSentiment.vaderSentiment import SentimentIntensityAnalyzer

    return SentimentIntensityAnalyzer()


@lru_cache(maxsize=4096)  # a pure function of the text; people repeat themselves
def _compound(text: str) -> float:
    """VADER's compound score of ``text``, from -1 (negative) to 1."""
    return float(_analyser().polarity_scores(text)["compound"])  # type: ignore[attr-defined]


def _replace(text: str, spans: list[tuple[int, int, int]], mark: str) -> str:
    """Replace the longest non-overlapping spans by ``@<mark><k>`` tokens."""
    taken: list[tuple[int, int]] = []
    chosen = []
    for start, end, k in sorted(spans, key=lambda x: (x[0] - x[1], x[0])):
        if all(end <= t0 or start >= t1 for t0, t1 in taken):
            taken.append((start, end))
            chosen.append((start, end, k))
    for start, end, k in sorted(chosen, reverse=True):
        text = text[:start] + f" @{mark}{k} " + text[end:]
    return text


def _pattern(phrases: Sequence[str]) -> Gated | None:
    """One regex for a thing's (or an abstract step's) phrases, longest first, plurals too
    (``None``: none is a name)."""
    kept = sorted((p for p in phrases if p and p not in _FILLER), key=len, reverse=True)
    if not kept:
        return None
    alternatives = "|".join(re.escape(p) for p in kept)
    return gated(rf"(?<![a-z@])(?:{alternatives})(?:e?s)?(?![a-z])")


def _spans(patterns: Sequence[Gated | None], text: str) -> list[tuple[int, int, int]]:
    """Every (start, end, index) at which one of ``patterns`` matches ``text``."""
    return [
        (m.start(), m.end(), i)
        for i, pattern in enumerate(patterns)
        if pattern is not None
        for m in pattern.finditer(text)
    ]


_CONTRACTED = Substitutions(_CONTRACTIONS)  # compiled once
_STRAY = gated(r"[^a-z0-9',;:.!? ]+")
_SPACES = gated(r"\s+")


@lru_cache(maxsize=4096)
def _normalise(text: str) -> str:
    text = text.lower().replace("’", "'")
    text = _CONTRACTED(text)
    return _SPACES.sub(" ", _STRAY.sub(" ", text)).strip()


def _strip_fillers(clause: str) -> str:
    words = [w for w in clause.split() if w not in ("please", "ok", "okay", "sure", "now", "just")]
    return " ".join(words)
