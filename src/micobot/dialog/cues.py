"""Cues the offline understanding reads before it grounds steps: informal spelling, answers'
polarity, corrections, questions, hand-backs and reports.

Each is a small, named rule over the normalised text, written from how people answer a
request (docs/dialog.md lists the kinds), not from any simulated person's phrase bank:

- **informal spelling** ("ill do it", "u", "gonna", "yep", "np", 👍) becomes the words the
  rest of the rules read;
- **polarity** of an answer: idioms whose negation means yes ("no problem", "I don't
  mind"), refusals without a "no" ("forget it", "I'd help, but I'm cooking", "later"),
  plain yeses and noes, and which of two opposite cues wins (the later, after a "but");
- **corrections** ("..., actually no, I meant ..."): the later clause is what was meant;
- **questions** that ask for information and commit nobody;
- **hand-backs** ("you do it", "do it yourself"): a refusal that gives the step to the
  robot; **reports** of work already done ("I already brought the bowl").
"""

from __future__ import annotations

import re
from enum import Enum

_INFORMAL = (
    (r"\bill\b", "i will"),
    (r"\bim\b", "i am"),
    (r"\bive\b", "i have"),
    (r"\bid\b", "i would"),
    (r"\bdont\b", "do not"),
    (r"\bdoesnt\b", "does not"),
    (r"\bcant\b", "can not"),
    (r"\bwont\b", "will not"),
    (r"\bdidnt\b", "did not"),
    (r"\bisnt\b", "is not"),
    (r"\bthats\b", "that is"),
    (r"\bits\b(?= (?:fine|ok|okay|done|yours|mine|on|in|not|all|a|the)\b)", "it is"),
    (r"\bu\b", "you"),
    (r"\bur\b", "your"),
    (r"\bya\b", "you"),
    (r"\bgonna\b", "going to"),
    (r"\bwanna\b", "want to"),
    (r"\bgotta\b", "have to"),
    (r"\blemme\b", "let me"),
    (r"\bgimme\b", "give me"),
    (r"\b(?:pls|plz|plez)\b", "please"),
    (r"\b(?:thx|ty|thnx|thanx)\b", "thanks"),
    (r"\b(?:yep|yup|yeah|yea|yah|ya+s+|yass)\b", "yes"),
    (r"\b(?:nah|nope|naw)\b", "no"),
    (r"\b(?:k|kk|okie|okey|okay|oki)\b", "ok"),
    (r"\bnp\b", "no problem"),
    (r"\bidk\b", "i do not know"),
    (r"\bsry\b", "sorry"),
    (r"\bprob\b", "probably"),
)
_EMOJI = (
    (r"[\U0001F44D\u2705\U0001F44C\u2714]", " ok "),  # thumbs up, check marks, OK hand
    (r"[\U0001F44E\u274C\U0001F645\u26D4]", " no "),  # thumbs down, cross, no gesture
)


def informal(text: str) -> str:
    """Lower-cased ``text`` with informal spellings and answer emoji written out."""
    out = text.lower().replace("\u2019", "'")
    for pattern, words in _EMOJI:
        out = re.sub(pattern, words, out)
    for pattern, words in _INFORMAL:
        out = re.sub(pattern, words, out)
    return out


class Polarity(Enum):
    """What an answer to a request says."""

    YES = "yes"
    NO = "no"
    NONE = "none"


# Negated words that mean yes: checked before any "no" or "not".
_YES_IDIOM = re.compile(
    r"\b(?:no problem|not a problem|no worries|not a big deal|no big deal|do not mind|"
    r"would not mind|wouldn't mind|don't mind|why not|no reason not to|can not say no|"
    r"how could i say no|not at all,? (?:leave|i will|i'll)|i do not see why not|"
    r"can not complain|of course not,? (?:i|i will))\b"
)
_YES = re.compile(
    r"^(?:yes|ok|sure|fine|alright|all right|of course|certainly|absolutely|definitely|"
    r"right|go on|okay|gladly|happily|aye|affirmative|deal|done)\b|"
    r"\b(?:i will do it|i will do that|i will do this|i can do (?:it|that|this)|on it|will do|"
    r"leave it (?:to|with) me|consider it done|i (?:have )?got (?:it|this|that)|got it|i guess|"
    r"i suppose|if i must|if i have to|if you insist|happy to|glad to|sure thing|count me in|"
    r"i am in(?! the| a | my)|i will handle|i will take care|fine by me|works for me|"
    r"sounds good|sounds fine|"
    r"fair enough|why not|let me do (?:it|that)|i can manage|i will manage|no problem|"
    r"i could do (?:it|that)|i can help|i will help|i am on it|coming up|yes please|you bet|"
    r"no trouble|not a problem|would not be a problem|reluctantly|alr|alright then|oh alright)\b"
)
_YES_ANYWHERE = re.compile(r"\b(?:yes|ok|sure|fine|alright|okay)\b")
_FIRM_NO = re.compile(
    r"\b(?:definitely|absolutely|certainly|of course|surely) not\b|\bno\s*[.!]*$|"
    r"[.!?,;]\s*no\b[.!]*"
)
_NO = re.compile(
    r"^(?:no|not now|never|negative)\b|\b(?:definitely not|absolutely not|certainly not|"
    r"of course not|no way|not happening|forget it|forget about it|i refuse|refuse to|"
    r"i will pass|i would pass|i'll pass|pass on (?:that|this|it)|no thanks|no thank you|"
    r"count me out|leave me out|not a chance|not in a million|not doing (?:it|that|this)|"
    r"not going to|will not|do not want|would rather not|rather not|not now|not right now|"
    r"not at the moment|not today|not yet|maybe later|later|after (?:my|i|the|this|lunch|dinner)|"
    r"give me (?:an) hour|"
    r"busy|cooking|on (?:a|the) (?:call|phone)|not my job|not touching|can not right now|"
    r"i can not|i could not|no can do|i do not think so|not really|hard pass|skip|"
    r"not feeling it|not up for|too tired|my hands are full|ask me later|another time|"
    r"some other time|i am not doing|i am not going|no chance|nope|ask me again|too much|"
    r"hassle|rather keep|prefer not|would prefer not|^pass\b|somebody else|someone else|"
    r"should not be|not steady|not strong enough|can wait|not fetching|not going to fetch|"
    r"do i have to|not for me)\b"
)
_BUT = re.compile(r"\bbut\b|\bhowever\b|\bthough\b|\bexcept\b")
_POLITE_REFUSAL = re.compile(
    r"\b(?:i would love to|i would like to|i would help|i would do it|i would|i wish i could|"
    r"love to|i want to|i would really like to|normally i would|happy to)\b[^.!?]*?\b(?:but|"
    r"however|though)\b"
)
_HAND_BACK = re.compile(
    r"\b(?:you do it|you do that|you can do it|you can do that|do it yourself|do that yourself|"
    r"your job|you handle it|you take care of it|you take it|that is on you|that is yours|"
    r"all yours|over to you|you have got this|your turn)\b"
)
_CORRECTION = re.compile(
    r"(?:^|[,.;!?]\s*)(?:oh |ah |um |hmm )?(?:actually|wait|no wait|sorry|scratch that|"
    r"i mean|i meant|on second thought|hang on|correction|let me rephrase|never mind)\b"
    r"[,.!]?\s*(?:no\b[,.!]?\s*)?"
)
_QUESTION_START = re.compile(
    r"^(?:which|what|where|why|how|when|who|whose|is|are|was|were|do|does|did|has|have|"
    r"should|shall i|can i|could i|am i|is it|is there|are there|any)\b"
)
_OFFER_QUESTION = re.compile(
    r"\b(?:shall i|should i|want me to|do you want me to|would you like me to|need me to|"
    r"can i help|let me|how about i|what if i)\b"
)
_REQUEST = re.compile(r"\b(?:could you|can you|would you|will you|would you mind|please)\b")
_REPORT = re.compile(
    r"\b(?:already|ago|finished|came off|fell off|is in now|are in now|^done\b|"
    r"i have (?:done|brought|put|opened|poured|folded|wrapped|covered|attached|"
    r"cut|taken|fetched|finished|moved|got)|i did (?:it|that|this|the)|(?:it|that) is done|"
    r"finished (?:the|it|that)|done with|all done|i just (?:did|brought|put|opened|poured))\b"
)
_NOT_WHAT_I_SAID = re.compile(
    r"\b(?:not what i (?:said|meant|mean)|that is not what i|i did not say that|"
    r"i never said|you misunderstood|that is wrong|you got it wrong)\b"
)


def after_correction(text: str) -> str:
    """The part of ``text`` after its last correction marker (all of it without one), when
    something follows the marker."""
    last = None
    for match in _CORRECTION.finditer(text):
        if text[match.end() :].strip():
            last = match
    if last is None:
        return text
    rest = text[last.end() :].strip()
    # a line that opens with "sorry," keeps its words unless two or more follow
    return rest if last.start() > 0 or len(rest.split()) >= 2 else text


def polarity(text: str) -> tuple[Polarity, float]:
    """Whether ``text`` answers a request with yes or no, and how sure the cues are.

    Idioms whose negation means yes come first; a polite or deferring refusal ("I'd love
    to, but ...") is a no; of a yes and a no on either side of a "but", the later wins.
    """
    if _YES_IDIOM.search(text) and not _POLITE_REFUSAL.search(text):
        return Polarity.YES, 0.9
    if _POLITE_REFUSAL.search(text):
        return Polarity.NO, 0.85
    if _FIRM_NO.search(text):  # "Definitely not.", "Oh great, another chore. No."
        return Polarity.NO, 0.85
    yes, no = _YES.search(text), _NO.search(text)
    if yes and no:
        parts = _BUT.split(text)
        if len(parts) > 1:  # "ok, but not now": the later part wins
            later = parts[-1]
            if _NO.search(later) and not _YES.search(later):
                return Polarity.NO, 0.75
            if _YES.search(later) and not _NO.search(later):
                return Polarity.YES, 0.75
        first = Polarity.YES if yes.start() < no.start() else Polarity.NO
        return (Polarity.NO if first is Polarity.YES else Polarity.YES), 0.4  # unsure
    if no:
        return Polarity.NO, 0.9
    if yes:
        return Polarity.YES, 0.9
    if _YES_ANYWHERE.search(text):  # "The lid? Sure, fine.", "Ugh, fine."
        return Polarity.YES, 0.75
    return Polarity.NONE, 0.0


def hands_back(text: str) -> bool:
    """The person gives the step back to the robot ("you do it", "do it yourself")."""
    return bool(_HAND_BACK.search(text))


def is_question(text: str) -> bool:
    """A question for information, not a request to the robot nor an offer."""
    if _REQUEST.search(text) or _OFFER_QUESTION.search(text) or "how about" in text:
        return False
    stripped = text.strip()
    return stripped.endswith("?") and bool(_QUESTION_START.search(stripped))


def reports_done(text: str) -> bool:
    """The person says some work is already done ("I already brought the bowl")."""
    return bool(_REPORT.search(text))


def retracts(text: str) -> bool:
    """ "No, that's not what I said": the person takes back what the robot understood."""
    return bool(_NOT_WHAT_I_SAID.search(text))
