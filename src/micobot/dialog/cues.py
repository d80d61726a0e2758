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
from functools import lru_cache

from micobot.dialog.gated import Substitutions, gated

_INFORMAL = (
    # answers that open with both words: "yeah nah" (Australia, New Zealand) and "yeah no"
    # say no, "nah yeah" and South African "ja, no" say yes
    (
        r"^(?:yeah|yea|yes)[,.]? (?:nah|naw)\b|"
        r"^yeah,? no\b(?![ ,]+(?:problem|worries|bother|stress))",
        "no",
    ),
    (r"^(?:nah|naw|no),? (?:yeah|ja)\b|^ja,? (?:no|nee)\b", "yes"),
    (r"\bja\b", "yes"),
    (r"^y\W*$", "yes"),  # a line of one letter, typed: "y", "n"
    (r"^n\W*$", "no"),
    (r"\bsweet as\b", "ok"),
    # Jamaican English: "mi wi bring it", "yuh do it yuhself", "di bowl", "mi nah touch it"
    (r"\bya man\b", "yes"),
    (r"\bmi (?:nah|nuh|naa|nah go)\b", "i will not"),
    (r"\bmi (?:wi|will|a go|ago|gwine|soon)\b", "i will"),
    (r"\bwaan\b", "want"),
    (r"\bpon\b", "on"),
    (r"\b(want|give|tell|for|to|help|pass|hand|bring|show) mi\b", r"\1 me"),
    (r"\bmi\b(?= (?:[a-z]+)\b)", "i"),
    (r"\byuhself\b", "yourself"),
    (r"\byuh\b", "you"),
    (r"\bcyaan\b", "can not"),
    (r"\bdi\b", "the"),
    (r"\bdat\b", "that"),
    (r"\bdis\b", "this"),
    (r"\bever(?:y)?ting\b", "everything"),
    (r"(?<=[a-z]) dem\b(?=\W*$|[,.])", ""),  # "di scissors dem": a plural, not "them"
    # Yorkshire: "tha fetches t'ribbons", "I'll get 'em mesen", "owt", "nowt"
    (r"\b(?:thee|tha)\b", "you"),
    (r"\bt'(?=[a-z])", "the "),
    (r"\bmesen\b", "myself"),
    (r"\bnowt\b", "nothing"),
    (r"\bowt\b", "anything"),
    (r"\ban'(?=\s)", "and"),
    (r"\bwi'(?=\s)", "with"),
    # Singapore's particles and Filipino "po" carry manners, not meaning
    (r"[,]?\s*\b(?:lah|leh|lor|hor|meh|po)\b(?:[?!,](?=\s))?", ""),
    (r"\bsige\b", "ok"),
    # "..., just that one", "dat's all": what was named and nothing else
    (r",? (?:hey,? )?(?:just|only) (?:that|this)(?: one)?(?=\s*(?:[,.!?]|$))", ", nothing else"),
    # the robot addressed ("yo robot, bring me the tray", "..., robot."): no part of the ask
    (r"^(?:(?:yo|hey|oi|ok|okay|so|right)[,]? )*(?:robot|tiago)\b[,:]?\s*", ""),
    (r",? (?:robot|tiago)(?=\s*[.!?]*$)", ""),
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
    (
        r"\bits\b(?= (?:fine|ok|okay|done|yours|mine|on|in|not|all|a|the|open|empty|full|ready|"
        r"stuck|broken|finished|here|there|out)\b)",
        "it is",
    ),
    (r"\bu\b", "you"),
    (r"\br\b", "are"),
    (r"\bur\b", "your"),
    # "ya, sure", "ya ya i pour": yes; "see ya", "ya bring it": you
    (
        r"^ya(?:[\s,]+ya)*\b"
        r"(?=[,!.]|\s+(?:sure|ok|okay|both|fine|i|no problem|no bother|no worries|of course)\b"
        r"|\s*$)",
        "yes",
    ),
    (r"\bya\b", "you"),
    (r"\bgonna\b", "going to"),
    (r"\bwanna\b", "want to"),
    (r"\bgotta\b", "have to"),
    (r"\blemme\b", "let me"),
    (r"\bgimme\b", "give me"),
    (r"\b(?:pls|plz|plez)\b", "please"),
    (r"\b(?:thx|ty|thnx|thanx)\b", "thanks"),
    (r"^ta\b(?=\W|$)|\bta(?= (?:very much|love|pet|mate|duck|though)\b|[,!.]|\s*$)", "thanks"),
    (r"\b(?:yep|yup|yeah|yea|yah|ya+s+|yass)\b", "yes"),
    (r"\b(?:nah|nope|naw)\b", "no"),
    (r"\b(?:k|kk|okie|okey|okay|oki)\b", "ok"),
    (r"\b(?:np|no prob|no probs)\b", "no problem"),
    (r"\bidk\b", "i do not know"),
    (r"\bsry\b", "sorry"),
    (r"\bprob\b", "probably"),
    (r"\bwheres\b", "where is"),
    (r"\bwhats\b", "what is"),
    (r"\bhows\b", "how is"),
    (r"\b(?:m8|mate|bro|dude|pal|buddy|mister)\b", " "),
    (r"\b4 me\b", "for me"),
    (r"\b2 me\b", "to me"),
    (r"\bem\b", "them"),
    (r"\bn\b", "and"),
    (r"\b(?:r|are)\b(?= (?:the|you|u|mine|yours|urs|here|there|on|in|done|ready)\b)", "are"),
    (r"\bl8r\b", "later"),
    (r"\bb4\b", "before"),
    (r"\bomw\b", "on my way"),
    (r"\byerself\b", "yourself"),  # "get it yerself"
    (r"\b(?:nuh|nuh uh|nuhuh|nay)\b", "no"),
    (r"\bye+s+\b", "yes"),
    (r"\bnooo+\b", "no"),  # stretched ("noooo"); Scots "noo" is "now", below
    (r"\bneednt\b", "need not"),
    (r"\bain'?t\b", "am not"),
    (r"([a-z])\1{2,}", r"\1"),  # "fiiine", "yesss": a stretched letter
    (r"\b(can|do|will|wull|would|could|should|did)(?:nae|na)\b", r"\1 not"),  # "cannae"
    (r"\bwull not\b", "will not"),
    (r"\bdae\b", "do"),
    (r"\bdinnae\b|\bdinna\b", "do not"),
    (r"\bah(?='(?:ll|m|ve|d)\b)", "i"),  # "ah'll get the tray"
    (r"\bjist\b", "just"),
    # unpunctuated speech: a yes that opens a new sentence ("... while I'm cooking fine I'll
    # get the drill") is marked as one, so that the later sentence can win
    (
        r"(?<=[a-z]) (fine|ok|okay|alright|all right|sure|yes|yeah) (?=(?:i will|i'll|ill) )",
        r". \1, ",
    ),
    (r"\baffirmative\b", "yes"),  # "Paper: affirmative. Car: negative."
    (r"\bnegative(?=\W*(?:$|[.,;:!]))", "no"),
    (r"(?<=[a-z]) plus (?=(?:the )?[a-z])", " and "),  # "lid plus ribbons"
    (r",?\s*\b(?:just )?so (?:you|u) know\b", ""),  # "..., just so you know": a remark
    # "hes doin the window" (each spelt whole, so that its gate is the word, not "he")
    (r"\bhes\b", "he is"),
    (r"\bshes\b", "she is"),
    (
        r"\b(doin|gettin|bringin|fetchin|puttin|cuttin|pourin|foldin|wrappin|takin|goin|makin|"
        r"havin)\b(?!')",
        r"\1g",
    ),
    (r"\byersel\b", "yourself"),
    (r"\bmasel\b", "myself"),
    (r"^ye\W*$", "yes"),  # a whole answer; within a line, Scots "ye" is "you"
    (r"\bye\b(?! olde)", "you"),
    (r"\s*&\s*", " and "),
    (r"^not (?:only|just) (?=(?:the|that|this) )", ""),  # "not only the window, the seats too"
    (r"\bnoo\b", "now"),
    (r"\bthey (?=[a-z]+s\b)", "the "),  # "they ribbons"
    (r"\b(i am|i'm|am|is|are) no (?=[a-z]+ing\b|the\b|doing|going|getting)", r"\1 not "),
    (r"(?<![,.;!?] )(?<!^)\bno the\b", "not the"),  # "the wheels, but no the tray"
    (r"\bshan'?t\b", "shall not"),
    (r"^i not (?=[a-z]+ing\b)", "i am not "),  # "I not carrying the wheels"
    (r"\b((?:only )?if you [^,.;!?]+?) will i\b", r"\1, i will"),  # "only if you ... will I wrap"
    # the subject left out: "can grab the shears, but ...", "will do the lid"
    (
        r"^(can|could|will) (?=(?:grab|get|fetch|bring|do|cut|pour|fold|wrap|put|take|open|tie|"
        r"swap|switch|fix|carry|handle|manage) \w)",
        r"i \1 ",
    ),
    # Scots "I'll no touch them"
    (
        r"\b(will|can|would|could|do|did) no (?!longer|problem|more|worries|bother)(?=[a-z])",
        r"\1 not ",
    ),
    (r"\b(?:haan|haanji|ji haan|han ji)\b", "yes"),
    (r"\bonly after (?=[a-z]+ing\b)", "just "),  # "I'm only after sitting down"
    (r"\bs'pose\b", "i suppose"),
    (r"\babeg\b,?", "please"),
    (r"\bno wahala\b", "no problem"),
    (r"\bi no (?:fit|go fit)\b", "i can not"),
    (r"\bi no (?:dey )?go\b", "i will not"),
    (r"\bi go (?=do|carry|bring|get|cut|fetch|find|put|pour|wrap|fold|help)\b", "i will "),
    (r"\b(do|cut|find|carry|bring|get|fetch|pour|wrap|fold|fix|change|put) am\b", r"\1 it"),
    (r"\burs\b", "yours"),
    (r"\bbrb,? (?=getting|grabbing|fetching|going to get)", "i am "),  # "brb getting the bag"
    (r"\b(?:afk|brb)\b", "away"),
    (r"\bnvm\b", "never mind"),
    (r"\bd'?accord\b", "ok"),
    (r"\bd'?you\b", "do you"),
    (r"^y'?all,? (?=i\b)", ""),  # "yall i got it": said to the room
    (r"\by'?all\b", "you"),
    (r"\bfixin'? to\b", "going to"),
    (r"\b(\w{2,})in'(?=[\s,.!?]|$)", r"\1ing"),  # "puttin'", "wrappin'"
    (r"\bshouldnt\b", "should not"),
    (r"\bwouldnt\b", "would not"),
    (r"\bcouldnt\b", "could not"),
    (r"\bhavent\b", "have not"),
)
_EMOJI = (
    (r"[\U0001F44D\u2705\U0001F44C\u2714]", " ok "),  # thumbs up, check marks, OK hand
    (r"[\U0001F44E\u274C\U0001F645\u26D4]", " no "),  # thumbs down, cross, no gesture
)


_INTERRUPTED = gated(r"(?<=[a-z])[\u2014\u2013]+\s*|(?<=[a-z])\s?--\s*")  # "get— no, you"
_PAUSE = gated(r"\s+[\u2014\u2013-]+\s+")  # "Wait — ok, yes"
# Run-on lines ("ill do the paper u do the car"): a new clause starts at a new subject,
# unless the word before it asks ("could you"), joins or governs it ("thank you", "if you").
_NEW_SUBJECT = gated(
    r"\s(?=(?:you (?:do|get|grab|bring|take|pour|fetch|fold|wrap|put|open|cut|find|go|can|"
    r"could|should|will|handle|carry|pick|tie|swap|switch|fit|make|finish)|you'll|i'll|i will|"
    r"i am going to|i can|let me)\b)"
)
_NOT_A_BOUNDARY = frozenset(
    "can could would will shall should do does did thank thanks if when that as so and but or "
    "than then because while once after before unless until whether are were have has had "
    "let want need tell see mind bet love hate like told ask asked for to with help make all "
    "though making letting having asking watching seeing sure "
    "see, mean, guess, think, hope, know, suppose, wish, reckon, believe".replace(",", "").split()
)


def run_ons(text: str) -> str:
    """``text`` with a comma where a run-on line starts a new subject."""
    out = []
    last = 0
    for m in _NEW_SUBJECT.finditer(text):
        before = text[: m.start()].rstrip()
        word = re.sub(r"[^a-z']", "", before.split()[-1]) if before.split() else ""
        clause = re.split(r"[,.;:!?]", before)[-1].split()
        # "can not you ...", "can't you ...": a question opens the clause, not a subject
        asks = (len(clause) == 2 and clause[0] in _AUXILIARIES and word == "not") or (
            len(clause) == 1 and word.endswith("n't")
        )
        if word and word not in _NOT_A_BOUNDARY and before[-1:] not in ",.;:!?" and not asks:
            out.append(text[last : m.start()] + ",")
            last = m.start()
    return "".join(out) + text[last:]


_AUXILIARIES = frozenset(["can", "could", "would", "will", "do", "does", "did", "should", "shall"])
# compiled once, each run only on a text that holds a piece of text it cannot match without
_SPELLINGS = Substitutions((*_EMOJI, *_INFORMAL))


@lru_cache(maxsize=4096)  # a pure function of the text; people repeat themselves
def informal(text: str) -> str:
    """Lower-cased ``text`` with informal spellings and answer emoji written out, a word
    broken off by a dash read as a self-correction, and run-on lines cut into clauses."""
    out = text.lower().replace("\u2019", "'")
    out = _INTERRUPTED.sub(", sorry, ", out)
    out = _PAUSE.sub(". ", out)
    out = _SPELLINGS(out)
    return run_ons(out)


class Polarity(Enum):
    """What an answer to a request says."""

    YES = "yes"
    NO = "no"
    NONE = "none"


# Negated words that mean yes: checked before any "no" or "not".
_YES_IDIOM = gated(
    r"\b(?:no problem|not a problem|no worries|not a big deal|no big deal|do not mind|"
    r"would not mind|wouldn't mind|don't mind|why not(?! you)|no reason not to|can not say no|"
    r"how could i say no|not at all,? (?:leave|i will|i'll)|i do not see why not|"
    r"can not complain|of course not,? (?:i|i will)|no bother|no sweat|no trouble|"
    r"not a bother|not any trouble|nothing to it|can not say i mind|will not say no|"
    r"would not say no|any reason not to|no reason why not|not opposed|no objection|"
    r"do not object|have no objection|can not see why (?:i|not)|see no reason (?:not|why not)|"
    r"not (?:difficult|hard|a problem|an issue|a bother|that hard|too hard|much trouble),? "
    r"(?:i can|i will|for me)|not not|say less|no dramas|too easy|not going to say no|"
    r"no reason,? (?:why )?(?:i|he|she|they) (?:can not|could not|should not)|no issues?|"
    r"no need to (?:even )?ask|"
    r"no choice|do not mind \w+ing|i suppose so|i guess so|no duh|"
    r"not that i (?:can not|could not)|twist my arm|go on then|not unwilling|"
    r"not you,? (?:i|me)\b(?! am not| will not| can not)|"
    r"(?:do not|can not) see why i (?:should not|would not|could not|can not)|"
    r"never said i (?:would not|will not|could not|can not|was not)|"
    # a refusal denied: "I didn't say I don't do seats"
    r"no stress|not even a problem|no hassle|no dramas|nope,? not at all|no fuss|no cap|"
    r"no doubt|no,? (?:no,? )?(?:(?:it is|that is|'s) (?:fine|ok|okay|alright),? )+i\b|"
    r"can not (?:really )?say no|"
    r"no,? (?:no,? )?do not worry,? i\b|no harm in trying|"
    r"(?:can not|could not) (?:possibly |really )?say no|"
    r"(?:will not|is not going to|are not going to) [a-z]+ (?:itself|themselves)|"
    r"(?:i did not|i do not|did i) say i (?:do not|would not|will not|can not|could not)|"
    # a no denied, or asked back and answered: "I'm not saying no", "Me? Refuse? Never.",
    # "Would I mind? Heavens, no.", "I wouldn't dream of making you carry them"
    r"(?:i am )?not saying no|refuse\?\W*(?:never|no|not likely)|"
    r"(?:it is )?not like i (?:can not|could not|will not|would not)|zero (?:problems?|issues?)|"
    r"(?:i am )?not saying (?:that )?i (?:will not|would not|can not|could not|do not want to)|"
    r"no biggie|why ever not|could not be easier|could not (?:possibly )?refuse|"
    r"(?:i am )?not (?:against|averse to)|far be it from me not to|"
    r"(?:i )?(?:will|would) not refuse|(?:i )?would not miss it|(?:would )?be daft not to|"
    r"no (?:honest )?reason (?:i can think of )?(?:for me )?not to|"
    r"(?:would|do) i mind\?\W*(?:[a-z]+,? )?(?:no|not at all|never)|"
    # "That won't be any trouble.", "I shouldn't think that'll be any bother"
    r"(?:will not|would not|should not|shall not|is not going to|'ll not) be (?:any|a|much of a|"
    r"too much|much) (?:trouble|problem|bother|hassle|issue)|"
    r"(?:should not|do not) think (?:that|it|this)(?:'ll| will| would|'d)? be (?:any|a|much of a|"
    r"too much|much) (?:trouble|problem|bother|hassle|issue)|"
    r"would not dream of (?:making|asking|letting|having) you)\b"
)
_YES = gated(
    r"^(?:yes|ok|sure|fine|alright|all right|of course|certainly|absolutely|definitely|"
    r"right|righto|right-o|go on(?!,? you\b)|okay|gladly|happily|aye|affirmative|deal|done|"
    r"by all means|agreed|"
    r"with pleasure|my pleasure|roger|will do|can do|go for it|i am on it|sure|"
    r"on my way|off i (?:go|trot|pop)|coming|uh huh|uh-huh|mhm|mm hm|very well|accepted|"
    r"affirmative|grudgingly|"
    r"copy|wilco|acknowledged|as you wish|go ahead|alrighty|okie dokie|sweet|bet|i guess|"
    r"i suppose|guess so|suppose so)\b|"
    r"^(?:ok,? |fine,? |alright,? )?i (?:will|shall|can)\W*$|"
    r"\b(?:i will do it|i will do that|i will do this|i can do (?:it|that|this)|on it|will do|"
    r"leave it (?:to|with) me|consider it done|i (?:have )?got (?:it|this|that)|got it|i guess|"
    r"i suppose|if i must|if i have to|if you insist|happy to|glad to|sure thing|count me in|"
    r"i am in(?! the| a | my)|i am your (?:guy|man|girl|woman|person)|i will handle|"
    r"i will take care|fine by me|works for me|"
    r"sounds good|sounds fine|(?:call|consider) (?:that|it) (?:agreed|settled|a deal)|"
    r"i will (?:give it a )?try|i will have a go|"
    r"fair enough|why not(?! you)|let me do (?:it|that)|i can manage|i will manage|no problem|"
    r"i could do (?:it|that)|i can help|i will help|i am on it|coming up|yes please|you bet|"
    r"no trouble|not a problem|would not be a problem|reluctantly|alr|alright then|oh alright)\b"
)
_YES_ANYWHERE = gated(r"\b(?:yes|ok|sure|fine|alright|okay)\b")
_FIRM_NO = gated(
    r"\b(?:definitely|absolutely|certainly|of course|surely) not\b|\bno\s*[.!]*$|"
    # "Would I mind? Yes, I rather would.": minding, said yes to
    r"\b(?:would|do) i mind\?\W*(?:(?:well|oh|honestly|actually|frankly),? )?"
    r"(?:yes|i (?:rather |really |actually |do |would )?(?:would|do|mind))\b|"
    r"\b(?:i think not|not likely|fat chance|no chance|not a hope|not a chance)\b|"
    r"\bi do not (?:think|reckon) i (?:will|can|could|would)\b(?! not)|"
    # "I'd be lying if I said I could": no ("... if I said no" is a yes)
    r"\blying if i said i (?:could|can|would|will|was able|might)\b|"
    r"\b(?:going to|will|have to|must|shall) pass on\b|"
    r"\b(?:going to|gonna|will|have to|must|shall|got to) say no\b|"
    r"[.!?,;]\s*no\b[.!]*|[.!]\s*not[.!]+$|\b(?:but|and) no\b(?! problem| worries| bother)|"
    r"(?:^|[.!?,;]\s*)(?:i will )?pass(?: thanks| thank you)?[.!]*$|"  # "... Pass.": no thanks
    r"(?:^|[.!?]\s*)(?:i am )?not doing(?: it| that| this)?[.!]*$"
)
_NO = gated(
    r"^(?:no|not now|never|negative)\b|\bi not (?:want|wanna|like|can|will|do|go|touch)\b|"
    r"\b(?:definitely not|absolutely not|certainly not|"
    r"of course not|no way|not happening|forget it|forget about it|i refuse|refuse to|"
    r"i will pass|i would pass|i'll pass|i shall pass|not the (?:best|right) person|"
    r"pass on (?:that|this|it|the|those)\b|no thanks|"
    r"no thank you|"
    r"count me out|leave me out|not a chance|not in a million|not doing (?:it|that|this)|"
    r"not going to|will not|do not want|would rather not|rather not|not now|not right now|"
    r"not at the moment|not today|not yet|maybe later|later|after (?:my|i|the|this|lunch|dinner)|"
    r"give me (?:an) hour|"
    r"busy|cooking|on (?:a|the) (?:call|phone)|not my job|not touching|can not right now|"
    r"i can not|i could not|no can do|i do not think so|not really|hard pass|skip|skipping|"
    r"not feeling it|not up for|too tired|my hands are full|ask me later|another time|"
    r"some other time|i am not doing|i am not going|no chance|nope|ask me again|too much|"
    r"hassle|rather keep|prefer not|would prefer not|^pass\b|somebody else|someone else|"
    r"should not be|not steady|not strong enough|can wait|not fetching|not going to fetch|"
    r"not for me|neither|none of (?:them|it|those)|not me|i am not [a-z]+ing|"
    r"declined?|rejected|negative|give (?:that|it|this)(?: one)? a miss|beg off|pass$|"
    r"not my (?:concern|problem|thing|department|area)|out of (?:my )?scope|no can do|"
    r"(?:have|got|need|must) to (?:go|leave|run|dash)|gotta (?:go|run)|i am off|i am leaving|"
    r"above my pay grade|i (?:just |only just )?(?:got comfortable|sat down)|"
    r"i am just (?:sitting|sat) down|(?:would|had) rather leave|"
    # hedges that turn a part down: "for the car, I'm not so sure", "we see after"
    r"(?:i am )?not so sure(?: about)?|i must leave|we (?:will |can )?see (?:after|later|about)|"
    r"(?:is|that is|'s) (?:another|a different) (?:matter|story)|(?:i am )?less sure(?: about)?|"
    r"i am afraid(?! so| of)|later maybe|i am away|i will be away|"
    r"(?:i am )?not (?:comfortable|confident|keen on|a fan of)|"
    r"i am not sure i (?:want|can|should)|(?:could|can|shall) we (?:maybe |just )?wait|"
    r"tied up|snowed under|swamped|(?:do not|have no) (?:have )?(?:the )?time|no time for|"
    r"knackered|exhausted|worn out|shattered|better not|not tonight|said no one ever|"
    r"unavailable|eventually|flat out|not permitted|not allowed|(?:is|are) off the table|"
    # "The wheels I'm declining.", "Cutting's a no from me.", "that's where I draw the line"
    r"declining|a no from me|having a laugh|draw the line|let (?:those|that|it|them) pass|"
    r"not agreed|"
    r"(?:outside|beyond) what i am (?:willing|able|prepared)|(?:not|less than) willing|unwilling|"
    r"(?:no|not(?: very| that| much)?) good (?:at|with)|(?:rubbish|hopeless|useless|terrible) "
    r"(?:at|with)|"
    r"(?:have |had )?given up|as far as i go|leave (?:it|that|them|those|the [a-z]+) alone|"
    r"(?:leave|save|keep) (?:it|that|this|them|the [a-z ]+?) (?:for|till|until) later|"
    r"not (?:your|a|the) [a-z]+ (?:person|guy|girl)|next time(?=\W*$)|"
    r"i (?:will|shall) leave(?! (?:it|that|this|them) (?:to|with) me)\b|"
    r"make a (?:proper |right |real )?(?:hash|mess|muck) of|not what it (?:was|used to be)|"
    # "that may be a bit difficult for me": a polite no
    r"(?:may|might|would|could|is|will be) (?:be )?(?:a bit |a little |rather |quite |too |very |"
    r"really )?(?:difficult|hard|tricky|much|a problem|beyond me) for me)\b"
)
# A yes that means no: sarcasm, and "yes, but later" kinds of excuse that need no "no".
_SARCASM = gated(
    r"\b(?:as if|yeah,? right|yes,? right|oh sure,? because|because i have (?:got )?nothing better|"
    r"nothing better to do|do i look like|in your dreams|over my dead body|dream on|"
    r"you wish|what am i,? your|am i your|who do you think i am|like i have time|"
    r"let me just drop everything|while i am at it|solve world hunger|cure cancer|"
    r"(?:yes|sure|ok)\W+(?:\w+\W+)?right after (?:i|you)|"
    r"sure,? and (?:i will|then)|good one|get real|"
    # "sure, let me just grow a third hand": a yes to something no one can do
    r"let me just (?:become|grow|turn into|learn|sprout|magic|conjure)|"
    r"(?:a|my) (?:third|extra) (?:hand|arm)|the dream job|the pinnacle of|"
    # a yes put off to a day that never comes
    r"when pigs fly|pigs might fly|hell freezes over|in another life|learn to fly|grow wings|"
    r"(?:win|won) the lott(?:o|ery)|"
    r"when the cows come home|not in this lifetime|not in a million years|said no one ever|"
    r"life(?:'s| is) calling|calling in life|try again|also love a pony|"
    # "Oh sure, I'll just hop across the room on my new hip, shall I?", "let me just carry
    # it with my broken wrist, great idea": a yes no one means
    r"(?:i will|let me) just [^.?!]*(?:shall i\?|great idea|brilliant idea|good idea\W*$))"
)
_EXCUSE = gated(
    r"\b(?:have to wait|has to wait|will have to wait|can wait|in the middle of|"
    r"(?:let me|i have to|i need to|i must|i want to|gotta) (?:just )?finish|"
    r"(?<!\bthe )(?<!\bthis )(?<!\bthat )\bfirst\W*$|"
    r"give me (?:a|an|five|ten|two|a few|some|one) ?(?:minute|minutes|sec|second|seconds|"
    r"moment|mo|min|mins|hour|bit)?|hang on|hold on|one sec|just a sec|sit (?:this|that) one out|"
    r"i would rather you|i would prefer you|rather you did|find another way|"
    r"(?:have|got|need|must) to (?:go|leave|run)|"
    r"all thumbs|too (?:sticky|tired|busy|heavy|far|lazy|sore|hard|fiddly)|i am (?:holding|"
    r"busy|cooking|eating|on|in|watching|working|feeding|driving|out|not able|unable)|"
    r"i have (?:hurt|injured|a bad|got a bad)|my (?:back|wrist|hands|hand|arm|knee|leg|eyes)\b|"
    r"not (?:able|strong|tall|good) enough|not in the mood|not now|can not be bothered|"
    r"let me (?:finish|drink|eat|sit|rest|relax)|i would rather (?:stay|sit|not|keep|rest)|"
    r"prefer to (?:stay|sit|rest|keep)|i am (?:literally |so |really |rather |quite |too )+"
    r"(?:tired|busy|exhausted|worn out|knackered|shattered)|doing (?:my )?(?:hw|homework)|"
    r"just did my nails|worn out|knackered|shattered)"
)
_SENTENCE = gated(r"[.!?;]+|\.\.\.|\u2026|\s-\s")
_BUT = gated(r"\bbut\b|\bhowever\b|\bthough\b|\bexcept\b")
_POLITE_REFUSAL = gated(
    r"\b(?:i would love to|i would like to|i would help|i would do it|i would|i wish i could|"
    r"love to|i want to|i would really like to|normally i would|happy to)\b[^.!?]*?\b(?:but|"
    r"however|though)\b"
)
_HAND_BACK = gated(
    r"\b(?:you do it|you do that|you can do it|you can do that|do it yourself|do that yourself|"
    r"your job|you handle it|you take care of it|you take it|that is on you|that is yours|"
    r"(?:is|are) your (?:part|task|work|share|department|responsibility)|"
    r"all yours|over to you|you have got this|your turn|"
    r"leave (?:that|it|this|them|that one|this one|those) (?:to|with|for) (?:you|yourself)|"
    r"(?:that|this|that one|this one|those|these),? i (?:will |shall |would )?leave "
    r"(?:to|with|for) (?:you|yourself)|"
    r"get (?:it|them) yourself|you will have to (?:do|get|fetch|bring|handle|manage) "
    r"(?:it|that|this|them|that one|this one)|"
    r"(?:i )?(?:would )?(?:prefer|sooner) (?:that )?you|manage without me|do it without me|"
    r"why not you|that is all you|^you(?=\W*$)|(?:a|your) (?:robot|you) job|"
    r"(?:^|[.!?,;] |\s)you go(?: then| ahead)?\W*$|"  # "not me getting up again, u go"
    # "No. Too heavy. You.", "Your task.": the step handed back in a word or two
    r"(?<=[.!?] )you(?=\W*$)|^your (?:task|part|department|shout)(?=\W*$)|"
    r"a job for (?:you|a robot)|"
    r"(?:^|[.!?] )(?:handle|deal with|sort) (?:it|that|this)\b|"
    # the robot asked for the step instead: "would you mind getting them?", "I'd like you to
    # place the bow yourself", "it makes more sense for you to bring it", "... Would you?"
    r"would you mind (?:getting|doing|bringing|fetching|grabbing|taking|placing|putting)|"
    r"(?:i would like|i want|i need) you to|(?:sense|better|easier) for you to|"
    r"(?:get|do|bring|fetch|grab|place|put|take|pour|fold|cut) (?:[a-z]+ ){0,3}yourself|"
    r"(?:would|could|can) you(?=[\s,.]*(?:(?:um|uh|er|please)[\s,.]*)?\?)|would you mind(?=\W*$)|"
    r"(?:that|this|it) one is (?:all )?yours|a you problem|(?<!not )(?<!no )your problem|"
    r"(?:i am )?leaving (?:[a-z]+ ){0,3}(?:with|to) you|"
    r"you are (?:perfectly |more than )?capable|leave the [a-z]+ (?:to|for|with) you)\b"
)
# "hang on", "hold on" as a pause before a correction, not "hold on the ribbons" (hold off them)
_HOLD_ON = r"(?:hang|hold) on(?! (?:the|that|this|to|with|a|it|them)\b)"
_CORRECTION = gated(
    r"(?:^|[,.;!?]\s*)(?:oh |ah |um |hmm |er |oops,? )?(?:actually|wait|no wait|sorry|"
    r"scratch that|er|erm|oops|i mean|i meant|on second thoughts?|correction|let me rephrase|"
    r"what am i saying|what was i thinking|amend that|my mistake|i withdraw that|strike that|"
    r"i take (?:that|it|all that) back|that came out wrong|i am getting ahead of myself|"
    r"scrub that|final answer|"
    r"never mind|make that|rather|or rather|no no|stop|" + _HOLD_ON + r"|i tell a lie|"
    r"i am (?:just |only )?(?:kidding|joking)|just (?:kidding|joking)|only joking|jk|"
    r"(?<=[.!] )(?:kidding|joking)|"
    # a "no" that takes back the sentence before it ("Get the wheels. No. Tray first.")
    r"(?<=[.;!?] )no(?! problem| worries| bother| rush| hurry| way| thanks| thank)|"
    r"(?<=[.;!?] (?:ah|oh|um) )no(?! problem| worries| bother| rush| hurry| way| thanks| thank)|"
    # "I'll get the scissors, no, the package, I mean": a thing put right after a comma
    r"(?<=, )(?<!no, )no(?=,? (?:the|only|just|i mean)\b))\b"
    r"[,.!:]?\s*(?:no\b[,.!:]?\s*)?|"
    # unpunctuated, as a speech recogniser writes it: "can you get the tray no wait i'll ..."
    r"(?<=\w )(?:no wait|wait no|actually no|no sorry|no excuse me|sorry i meant|sorry i mean|"
    r"no i mean|"
    r"no i meant|no actually|scratch that|wait actually|actually(?= (?:yes|yeah|fine|ok|sure)\b)|"
    r"oh wait|(?:wait )?never mind|wait(?= (?:yes|yeah|ok|okay|sure|i can|i will)\b))"
    r"\b\s*"
)
_MARKER_AHEAD = gated(
    r"(?:oh |ah |um |hmm |er )?(?:actually|wait|no wait|sorry|scratch that|i mean|i meant|"
    r"on second thoughts?|what am i saying|amend that|my mistake|that came out wrong|strike that|"
    r"never mind|make that|or rather|no no|" + _HOLD_ON + r"|i tell a lie|"
    r"i take (?:that|it|all that) back|scrub that|final answer|no)\b[,.!:;]?\s*"
)
_FIRST_WORD_CORRECTS = gated(
    r"^(?:oh |ah |um |hmm )?(?:actually|i mean|i meant|correction|scratch that|on second thought|"
    r"make that|no wait|wait,? no|sorry,? i meant|sorry,? i mean)\b"
)
_QUESTION_START = gated(
    r"^(?:which|what|where|why|how|when|who|whose|is|are|was|were|do|does|did|has|have|"
    r"should|shall i|can i|could i|am i|is it|is there|are there|any)\b"
)
_WH_QUESTION = gated(
    r"^(?:which|what|where|why|how (?!about)|when|whose)\b"
    r"(?!.*\b(?:i will|let me|you do|you get)\b)"
)
_ABILITY_QUESTION = gated(
    # every alternative starts at a word's edge: the guard spares the regex the other places
    r"(?=\b)(?:"
    r"\b(?:can|could) you (?:even|actually|really|physically)\b|^(?:can|could) not you\b|"
    r"\bare you (?:even )?(?:able|capable|allowed)\b|\bis it possible for you\b|"
    r"\bdo you know how to\b|\bcan you (?:\w+ )+or (?:not|nah|no)\W*$|"
    r"\b(?:(?:can|could) you|you (?:can|could))\b[^.;!?]*,? or (?:not|nah|no|is (?:that|it) "
    r"(?:beyond|too \w+ for) you)\?+\W*$|"
    r"\b(?:can|could|would) you (?:explain|tell me|say|remind me) (?:why|how|what|where|which|"
    r"when|if)\b|"
    # "can you hold a drill at all?", "could you tie a bow if I taught you?": about the robot
    r"\b(?:can|could) you [^,.;!?]*(?:\bat all|\bif i [^,.;!?]*)\?$|"
    # "do we really need tissue paper?", "can it wait till I'm off the phone?"
    r"^(?:do|does) we (?:really |even )?need\b|"
    # "done yet?", "so do you want me to pour all of it or": asked, whatever the words
    r"\byet\?$|\bor\W*$"
    r")"
)
# "Can't you put the lid on?", "would you not be able to manage it yourself?": asking if the
# robot can, not handing the step back (which gives a reason: "..., I'm busy")
_CHALLENGE = gated(
    r"^(?:(?:can|could|would|will) not you|(?:can|could|would) you (?:not|no)|"
    r"(?:wait,? |so,? |hang on,? )?you (?:can|could) not (?=.*\?$))\b[^,;.!]*\??$"
)


def challenges(text: str) -> bool:
    """ "Can't you put the lid on?": whether the robot can, asked, not a step handed back."""
    return bool(_CHALLENGE.match(text.strip()))


_TAG_QUESTION = gated(r"(?:,|\s)(?:right|correct|yeah|yes|is it|is that right)\?+\W*$")
_ASKS_TO_WAIT = gated(r"^can (?:it|that|this|they) wait\b.*\?$")  # a question, not "can wait"
# "should I cut along the top or the side?", "did you want them on the table or on the car?":
# which of two ways, asked
_WHICH_WAY = gated(
    r"(?:^|[.!?,] )(?:should|shall|do|does|did|would|will|is|are) (?:i|we|you|it|the \w+)\b"
    r"[^,;.!?]*,? or "
    r"(?!not\b)[^,;.!?]*\?"
)
# "You will bring scissor or I bring?", "you do the lid or me?": which of the two, asked in
# the words of a statement
_WHO_OF_TWO = r"(?:^|[.!?,] )(?:you|i)\b[^,;.!?]* or (?:i|you|me)(?: [a-z]+){0,2}\?$"
_ALTERNATIVES = gated(
    r"^(?!.*\b(?:you|i)\b)[^,;]* or [^,;]*\?$|" + _WHICH_WAY.pattern + "|" + _WHO_OF_TWO
)
_QUESTION_OPENER = gated(
    r"^(?:(?:sorry|i am sorry|sorry to (?:bother|trouble) you,? but|excuse me|pardon|um|uh|oh|"
    r"so|and|wait|hey|hmm|er|ooh|ah|may i ask|just to (?:confirm|check|clarify|be sure)|"
    r"just wondering|quick question)\W+)+"
)
_OFFER_QUESTION = gated(
    r"\b(?:shall i|should i|want me to|do you want me to|would you like me to|need me to|"
    r"can i help|let me|how about i|what if i)\b"
)
_REQUEST = gated(r"\b(?:could you|can you|would you|will you|would you mind|please)\b")
# what a remark after a question may not do for the line to stay a question: commit anyone
_COMMITS = gated(
    r"\b(?:i will|let me|i can|i shall|you (?:do|get|bring|fetch|grab|take|go|pour|put))\b|"
    # "Hand me that bit off the side table, yeah?": an order with a tag, not a question
    r"^(?:(?:please|just|now|ok|so|right)\W+)*(?:pass|hand|give|bring|get|fetch|grab|chuck|toss) "
    r"(?:me|us)\b|" + _REQUEST.pattern
)
# the work named as done at the end of a line ("Pour complete.", "wrapped, all done!")
_DONE_AT_END = (
    r"(?<!nearly )(?<!almost )(?<!not )(?<!be )(?<!get )(?<!been )(?<!consider it )"
    r"(?<!have it )(?<!get it )\b(?:complete|completed|finished|done)\W*$"
)
_REPORT = gated(
    # every alternative starts at a word's edge (the lookbehinds of the last look only
    # back): the guard spares the regex the other places of a line (10.5 -> 8.0 µs a long one)
    r"(?=\b)(?:"
    r"\b(?:already|ago|finished|came off|fell off|is in now|are in now|"
    r"^done\b(?! in (?:a|one|two|five|ten) (?:sec|second|minute|min|moment|mo|jiffy|tick))|"
    r"i have (?:done|brought|put|opened|poured|folded|wrapped|covered|attached|"
    r"cut|taken|fetched|finished|moved|got(?! (?:it|this|that|them)\b))|"
    r"(?:i|he|she|we|they) did (?:it|that|this|the)|(?:it|that) is done|"
    r"(?:i|we) (?:done|been and done) (?:it|that|this|them|those|the|both|all)\b|"  # "I done it"
    r"finished (?:the|it|that)|done with|all done|i just (?:did|brought|put|opened|poured)|"
    r"earlier|a minute ago|a moment ago|just now|^found (?:it|them|the)|i found|"
    r"i (?:spilled|spilt|dropped|broke|knocked|lost|tore|ripped|bent|finished|opened|poured|"
    r"folded|wrapped|brought|fetched|moved|attached|swapped|switched|cut|taped)\b|"
    r"is (?:full|empty|open|stuck|broken|blunt|done|ready|finished|on|in) now|"
    r"is now (?:full|empty|open|done|ready|finished|on|in)\b|"
    r"(?:is|are|'s) (?:dead|flat|out of (?:battery|charge))\b|^no [a-z]+ left\b|run out of|"
    r"gone missing|about to (?:fall|tip|drop|slip)|did the job|no idea where|"
    r"before you (?:even )?(?:asked|said)|got (?:squashed|crushed|broken|bent|torn|ripped|lost)|"
    r"^all (?:poured|done|wrapped|taped|folded|in|on)\b|has been (?:on|in|there|here)\b|"
    r"^(?:poured|opened|folded|wrapped|covered|attached|swapped|taped|fetched|brought|cut|"
    r"switched|fitted|tied)[.!]|"
    r"(?:is|are) (?:stuck|blunt|broken|jammed|empty|too (?:small|big|short))|"
    # "poured it", "wrapped!": the work named as done, with no one asked
    r"^(?:poured|opened|folded|wrapped|covered|attached|swapped|taped|fetched|brought|"
    r"mounted|installed) (?:it|them|that|the)\b)\b|" + _DONE_AT_END + ")"
)
# "Pour complete.", "wheels done!": a line that is only a step or thing and that it is done
_DONE_LINE = gated(r"^(?!as good as|will be|it will)(?:the )?[a-z]+(?: [a-z]+)? " + _DONE_AT_END)
# "you left the ribbon behind", "your gripper came up empty", "the bowl slipped": how the
# robot's attempt went, not a request.
_FAILED = gated(
    r"\b(?:you|it|that|your (?:gripper|hand|arm|claw))\s+(?:have\s+|has\s+)?"  # "you've knocked"
    r"(?:(?:just|totally|completely|literally|actually|really|only)\s+){0,2}"
    r"(?:[a-z]{2,}ed|left|broke|fell|lost|forgot|tore|spilt|came up|came off|missed|went)\b|"
    r"\b(?:slipped|fumbled|dropped|knocked over|fell off|fell over|came up empty|"
    r"did not (?:work|go|make it)|not quite|nearly|almost had it|missed|failed)\b|"
    # present tense, as some non-native speakers report: "you spill some on the table"
    r"\byou (?:spill|miss|knock|break|tear|bump)s?\b|\byou drop\w* .*\bon (?:the )?floor\b|"
    # a thing that will not do what it should: "the bit won't go in", "the ribbon's too short"
    r"\b(?:will not|would not|does not|did not|can not) (?:go|fit|stay|close|open|reach|stick|"
    r"come|turn|work|budge)\b|\b(?:is|are|was|were) (?:too|not) (?:short|long|big|small|tight|"
    r"loose|on|in|there|here|where)\b|'s not where\b"
)
_NOT_WHAT_I_SAID = gated(
    r"\b(?:not what i (?:said|meant|mean)|that is not what i|i did not say that|"
    r"i never said(?! i (?:would not|will not|could not|can not|was not))|you misunderstood|"
    r"that is wrong|you got it wrong)\b"
)


_SORRY = gated(r"(?:oh |ah |um |hmm |er )?sorry")
# what an apology before an excuse goes on with ("sorry, I'm rubbish at ribbons")
_EXCUSE_AFTER = gated(
    r"(?:i am|i have|i just|i really|i can not|i could not|i do not|i did not|i was|"
    r"my(?! mistake| bad| error)|but|about|"
    r"that was|for|to bother|if|he|she|they|we|it was)\b"
)


def _last_correction(text: str) -> re.Match[str] | None:
    """``text``'s last correction marker that something follows."""
    last = None
    for match in _CORRECTION.finditer(text):
        rest = text[match.end() :].strip()
        if not rest:
            continue
        # "No, sorry, I'm rubbish at ribbons", "..., sorry, I'm not sure I can carry it": an
        # apology before an excuse, not a correction
        if _SORRY.fullmatch(match.group(0).strip(" ,.;:!?")) and _EXCUSE_AFTER.match(rest):
            continue
        last = match
    return last


def before_correction(text: str) -> str:
    """What ``text`` said before its last correction (after any earlier one): "fetch me
    the scissors" in "Fetch me the scissors. Scratch that, the bowl."."""
    last = _last_correction(text)
    if last is None:
        return text
    head = text[: last.start()].rstrip(" ,.;:!?")
    # markers in a row ("Could you put the car in? No, sorry, I meant the paper."): what
    # they put right comes before the first of them
    while (prev := _last_correction(head)) is not None and prev.start() > 0:
        if _only_markers(head[prev.end() :]):
            head = head[: prev.start()].rstrip(" ,.;:!?")
        else:
            break
    return after_correction(head)


def _only_markers(text: str) -> bool:
    """``text`` holds nothing but correction markers ("sorry", "no, wait")."""
    rest = text.strip(" ,.;:!?")
    while rest and (more := _MARKER_AHEAD.match(rest)):
        rest = rest[more.end() :].strip(" ,.;:!?")
    return not rest


def until_last_correction(text: str) -> str:
    """``text`` up to its last correction marker (all of it without one)."""
    last = _last_correction(text)
    return text if last is None else text[: last.start()].rstrip(" ,.;:!?")


# what may follow a "no" that answers rather than corrects: "No, thank you.", "No, man."
_ONLY_MANNERS = gated(
    r"^(?:thank you|thanks|thanks all the same|man|mate|love|dear|pal|buddy|dude|sir|madam|"
    r"sorry|ta|cheers)(?: (?:very much|though|anyway|all the same))?\W*$"
)


def after_correction(text: str) -> str:
    """The part of ``text`` after its last correction marker (all of it without one), when
    something follows the marker."""
    last = _last_correction(text)
    if last is None:
        return text
    rest = text[last.end() :].strip()
    if _ONLY_MANNERS.match(rest):
        return text  # "... very nice. No, thank you.": a no said politely, not a correction
    if last.start() == 0 and not _FIRST_WORD_CORRECTS.match(text):
        return text  # "Oops, you dropped it.", "Sorry, I'm busy": nothing before to correct
    # a line that opens with "actually," keeps its words unless two or more follow
    if last.start() == 0 and len(rest.split()) < 2:
        return text
    # markers in a row ("no, I tell a lie, ...", "sorry, no, never mind, ..."): what the
    # speaker meant comes after the last of them
    while (more := _MARKER_AHEAD.match(rest)) and rest[more.end() :].strip():
        rest = rest[more.end() :]
    return rest


_POLITE_TAG = gated(
    r",?\s*\bif you (?:do not|would not|don't|wouldn't) mind\b|"
    r"[.!,]?\s*\bhappy now\?*$"  # "Fine, the bit and the swap. Happy now?": a grumble
)
_SHORT_WAIT = gated(
    r"^(?:(?:just|ok|okay)\s+)?(?:give me|gimme|one|just a|wait a|hang on a|hold on a)\s+"
    r"(?:a\s+)?(?:sec|second|minute|moment|mo|min|tick)$"
)


_PUT_OFF = gated(
    r"\b(?:later|next time|not now|not right now|not yet|another time|some other time|"
    r"tomorrow|in a while|later on)(?: maybe| perhaps| i guess)?\W*$"
)
# a yes put off to another time: "I'll do it tomorrow", "I can get them in a while" (not
# "I'll do it after the bag", the order of the steps)
_DEFERRED_YES = gated(
    r"\bi (?:will|can|shall|could) (?:do|get|fetch|grab|sort|handle) (?:it|that|them|this|those)"
    r" (?:later|later on|in a while|in a bit|tomorrow|next week|another time|some other time|"
    r"another day)\b"
)
_DENIED_REFUSAL = gated(
    r"\b(?:(?:it is |it was )?not (?:that|like|as if|as though),? i (?:do not|can not|will not|"
    r"could not|would not|am not)|(?:it is )?not (?:like|as if|as though) you (?:can|could))\b"
    # the rest of that clause: "... can't do the lid yeah I'll do it" keeps "yeah I'll do it"
    r"[^,.;:!?]*?(?=[,.;:!?]|\s(?:yes|ok|so|fine|i will|i can|i shall|i do)\b|$)"
)


def without_denials(text: str) -> str:
    """``text`` without the refusals it denies ("it's not as if I can't ...", "not that I
    don't want to", "it's not like you can do it"): they say neither yes nor no, nor who
    does what; what follows them answers ("... I'll open it", "... I simply cannot")."""
    if "not" not in text:
        return text
    out, denied = _DENIED_REFUSAL.subn("", text)
    return re.sub(r"^[\s,.;:]+", "", out) if denied else text


@lru_cache(maxsize=4096)  # a pure function of the text, asked of a clause often
def polarity(text: str) -> tuple[Polarity, float]:
    """Whether ``text`` answers a request with yes or no, and how sure the cues are.

    Idioms whose negation means yes come first; a polite or deferring refusal ("I'd love
    to, but ...") is a no; of a yes and a no on either side of a "but", the later wins.
    """
    text = _POLITE_TAG.sub(" ", text)  # "..., if you don't mind": manners, not consent
    if _SARCASM.search(text):
        return Polarity.NO, 0.8
    if _YES_IDIOM.search(text) and not _POLITE_REFUSAL.search(text):
        return Polarity.YES, 0.9
    if _POLITE_REFUSAL.search(text):
        return Polarity.NO, 0.85
    if _FIRM_NO.search(text):  # "Definitely not.", "Oh great, another chore. No."
        return Polarity.NO, 0.85
    if _DEFERRED_YES.search(text):  # "I'll do it tomorrow.": not now, when it is asked
        return Polarity.NO, 0.75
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
        later = Polarity.NO if first is Polarity.YES else Polarity.YES
        put_off = _PUT_OFF.search(text)
        if first is Polarity.YES and put_off and put_off.start() > yes.start():
            return Polarity.NO, 0.75  # "Sure, later.", "sure sure, next time": put off
        sentences = [p for p in _SENTENCE.split(text) if p.strip()]
        for sentence in reversed(sentences):  # "Nope. Hmm, fine, I'll go.": changed mind
            y, n = _YES.search(sentence), _NO.search(sentence) or _EXCUSE.search(sentence)
            if n and not y and _SHORT_WAIT.match(sentence.strip(" .!,")):
                continue  # "Fine. Give me a sec.": a yes in a moment
            if bool(y) != bool(n):
                return (Polarity.YES if y else Polarity.NO), 0.75
        return later, 0.4  # unsure
    changed = _changed_mind(text)
    if changed is not None:  # "Nope. Hmm, fine, I'll go.": the last sentence's answer
        return changed, 0.75
    if no:
        return Polarity.NO, 0.9
    if yes:
        return Polarity.YES, 0.9
    excuse = _EXCUSE.search(text)
    if (
        excuse
        and _YES_ANYWHERE.search(text)
        and _SHORT_WAIT.match(text[excuse.start() :].strip(" .!,"))
    ):
        return Polarity.YES, 0.75  # "Mm. Fine. Give me a sec."
    if excuse:  # "I'm holding the baby", "let me finish my tea first"
        return Polarity.NO, 0.7
    if _YES_ANYWHERE.search(text):  # "The lid? Sure, fine.", "Ugh, fine."
        return Polarity.YES, 0.75
    return Polarity.NONE, 0.0


# "you get them", "u go get em", "I'd rather you did that one": the robot as the subject of
# a doing verb, in a clause of its own (not "thank you", "you know", "are you sure").
_YOU_ACT = gated(
    r"(?:^|[,.;!?]\s*|\b(?:no|nope|not me|rather|but|so|then|and)\s+)(?:you|you can|you could|"
    r"you should|you will|you go|you just)\s+(?!know|are|were|see|mean|think|sure|there|"
    r"again|too|guys|two|all|have\s+(?:had|been|done|got|[a-z]+ed)\b|"
    r"(?:will |just )*(?:have|need) to wait\b|wait\b)"
    r"(?:go\s+)?[a-z]+|"
    # a carer's "hand her the wheels": the robot brings it to the person they speak for
    r"^(?:please )?(?:hand|pass|give|bring|fetch|get) (?:her|him)\b"
)
_YOURS = gated(
    r"\byourself\b|\brather you\b|\bon you\b|"
    # "that one's for you", "both for you, I'm afraid" (not "I'll pour it for you")
    r"\b(?:a job|one|that|this|it|both|all|the lot) is for you\b|"
    r"(?:^|[.!?,;] )(?:that one|this one|one|that|this|both|both of them|all|all of it|the lot)"
    r" for you\b"
)


_INTERJECTION = gated(r"^(?:(?:oh|ah|hmm+|um+|er+|well|wait|ok so|so|then|ugh)[\s,.!]*)+")


@lru_cache(maxsize=4096)  # a pure function of the text, asked of a clause often
def _changed_mind(text: str) -> Polarity | None:
    """Of sentences that answer differently, the last one's answer (``None``: they agree,
    or fewer than two answer)."""
    answers = []
    for sentence in _SENTENCE.split(text):
        sentence = _INTERJECTION.sub("", sentence.strip(" ,"))
        if not sentence:
            continue
        y = _YES.search(sentence) or _YES_ANYWHERE.search(sentence)
        n = _NO.search(sentence) or _EXCUSE.search(sentence) or _FIRM_NO.search(sentence)
        if _YES_IDIOM.search(sentence):
            y, n = y or _YES_IDIOM.search(sentence), None
        if n and not y and _SHORT_WAIT.match(sentence.strip(" .!,")):
            continue  # "I guess. Give me a sec.": a yes in a moment
        if bool(y) != bool(n):
            answers.append(Polarity.YES if y else Polarity.NO)
    if len(set(answers)) < 2:
        return None
    return answers[-1]


@lru_cache(maxsize=4096)  # a pure function of the text, asked of a clause often
def agrees_somewhere(text: str) -> bool:
    """Some part of ``text`` says yes, or the person takes something on ("Cutting, okay.",
    "I'll open it"): a no elsewhere may then be a partial answer."""
    return any(
        _YES.search(p) or _YES_ANYWHERE.search(p) or _TAKES_ON.search(p)
        for p in _SENTENCE.split(text) + _BUT.split(text)
    )


_TAKES_ON = gated(
    r"\b(?:i will|i can|i am going to|let me|leave [a-z ]+ to me|accepted|i (?:bring|do|take|"
    r"accept|get|grab|fetch|open|pour|fold|wrap|handle|cut|put|swap|switch|find|attach|mount))\b"
)


def hands_back(text: str) -> bool:
    """The person gives the step back to the robot ("you do it", "do it yourself")."""
    return bool(_HAND_BACK.search(text) or _YOURS.search(text))


def robot_does(text: str) -> bool:
    """A clause has the robot do something ("you get them", "u go get em"); with a refusal,
    the refused step is handed to it."""
    return bool(_YOU_ACT.search(text))


_NOT_A_QUESTION = gated(
    # "what a nice flat", "how lovely": exclamations; "isn't it?", "aren't you?": a tag
    r"^(?:what an? |how (?:lovely|nice|cute|sweet|kind|clever|funny|odd|strange|weird)\b)|"
    r"\b(?:is not|are not|was not|were not|do not|does not|did not|have not|has not) "
    r"(?:it|you|they|he|she|we|that|this|there)\?$"
)


def exclaims(text: str) -> bool:
    """An exclamation or a tag question ("what a nice flat", "lovely weather, isn't it?"):
    a remark, whatever its question mark."""
    return bool(_NOT_A_QUESTION.search(text.strip()))


_BARE_QUESTION = gated(
    # a question typed without its question mark: "does the window go on before the seats",
    # "where are the scissors", "is the car going in the box or nah"
    r"^(?:(?:wait|ok|so|um|hey|and|but)\W+)?(?:(?:does|did|is|are|was|were|has|have) "
    r"(?:the|it|this|that|there|he|she|they|we|my|your)\b|do (?:you|i|we)\b|"
    r"(?:where|what|which|why|how|when|who)\b(?! about))"
)


@lru_cache(maxsize=4096)  # a pure function of the text, asked of a clause often
def is_question(text: str) -> bool:
    """A question for information, not a request to the robot nor an offer."""
    stripped = text.strip()
    if _NOT_A_QUESTION.search(stripped):
        return False
    if (
        not stripped.endswith(("?", ".", "!"))
        and _BARE_QUESTION.match(stripped)
        and not _REQUEST.search(stripped)
        and not _OFFER_QUESTION.search(stripped)
    ):
        return True
    sentences = [p.strip() for p in re.split(r"(?<=[.!?])\s+", stripped) if p.strip()]
    last = sentences[-1] if sentences else stripped
    opened = _QUESTION_OPENER.sub("", stripped)  # "Excuse me, which bowl ...?"
    for candidate in dict.fromkeys((stripped, last, opened)):
        if _WH_QUESTION.match(candidate) and (
            candidate.endswith("?") or len(candidate.split()) <= 6
        ):
            return True  # "how much should I pour?", "wheres the bowl", "The lid? Which lid?"
    first = _QUESTION_OPENER.sub("", sentences[0]) if len(sentences) > 1 else ""
    after = " ".join(sentences[1:])
    if (
        first.endswith("?")
        and _WH_QUESTION.match(first)
        and not _COMMITS.search(after)
        and polarity(after)[0] is Polarity.NONE  # "Why would I? Not my job.": a refusal
    ):
        return True  # "Which scissors? There are two pairs in the drawer."
    if _TAG_QUESTION.search(stripped) and not _COMMITS.search(stripped):
        return True  # "The car goes in after the paper, right?"
    if _ABILITY_QUESTION.search(stripped) or challenges(stripped) or _ASKS_TO_WAIT.match(stripped):
        return True  # "can you even hold a drill?": what the robot can do, not a request
    if (
        stripped.endswith("?")
        and _ALTERNATIVES.search(stripped)
        and (not _OFFER_QUESTION.search(stripped) or _WHICH_WAY.search(stripped))
    ):
        return True  # "Lid now or after the ribbons?": which of two, asked
    if _REQUEST.search(text) or _OFFER_QUESTION.search(text) or "how about" in text:
        return False
    return stripped.endswith("?") and bool(
        _QUESTION_START.search(stripped) or _QUESTION_START.search(opened)
    )


_MISSING = gated(
    r"\b(?:i )?(?:can not|could not|do not|can't) (?:find|see|spot) (?:the |that |it|them|any)"
    r"[^,.;!?]*\b(?:anywhere|at all)\b|\bno idea where\b|^no [a-z]+ left\b|"
    r"\b(?:have|has) run out of\b"
)


def says_missing(text: str) -> bool:
    """ "I can't find the scissors anywhere": where a thing is not, a report, not a refusal."""
    return bool(_MISSING.search(text))


def reports_done(text: str) -> bool:
    """The person says some work is already done ("I already brought the bowl")."""
    return bool(_REPORT.search(text))


def names_done(text: str) -> bool:
    """The line is only a step or thing and that it is done ("Pour complete.")."""
    return bool(_DONE_LINE.match(text))


def reports_failure(text: str) -> bool:
    """The person tells the robot how its attempt went wrong ("you dropped the bowl")."""
    return bool(_FAILED.search(text)) and not _REQUEST.search(text)


_EVALUATIVE = gated(
    r"\b(?:so|such|how|what a|really|very|pretty|quite) (?!much|many|long)[a-z]+|\b(?:lovely|"
    r"pretty|amazing|awesome|great|nice|cute|cool|tacky|ugly|loud|beautiful|gorgeous|clever|"
    r"smart|tired|glad|happy|love|hate|bored|fun|teamwork|cheers|ta|lol|haha|wow|gosh|phew|"
    r"nephew|niece|weather|song|music|coffee|tea|dinner|weekend|birthday|sister|brother|mum|"
    r"mom|dad|friend|wife|husband|kids|used to|for a living)\b|!$"
)
_FACT = gated(
    r"\b(?:there (?:is|are)|is on|are on|is in|are in|is at|are at|is by|are by|missing|still|"
    r"not there|already|where|would be nice|would be better|should be|laying|lying|wrong|"
    r"upside down|crooked|loose|flatter|straighter|tighter)\b"
)


def rhetorical(text: str) -> bool:
    """A question that refuses ("Why would I?", "Do I look like your butler?")."""
    if _ALTERNATIVES.search(text.strip()) or challenges(text) or _ASKS_TO_WAIT.match(text):
        return False  # "Lid now or after the ribbons?", "Couldn't you?": asked, not refused
    return bool(_NO.search(text) or _SARCASM.search(text))


def chats(text: str, sentiment: float) -> bool:
    """Small talk: an evaluative or social line with no fact about the task in it."""
    if _FACT.search(text) or reports_done(text) or reports_failure(text):
        return False
    return bool(_EVALUATIVE.search(text)) or abs(sentiment) >= 0.4


_NO_THEN_MARKERS = gated(
    r"\b(?:no|nope|nah)\b\W*(?:(?:i tell a lie|never mind|i mean|actually|sorry|wait|"
    r"hang on|hold on|scratch that)\b\W*)*$"
)
_RE_AGREES = gated(
    r"\b(?:i will|i can|i am going to|i am gonna|let me|i shall|yes|yeah|sure|okay|ok|fine|"
    r"alright|go on)\b"
)


def takes_back_yes(said: str, meant: str) -> bool:
    """ "Yes. Wait, no, the paper always tears when I touch it.": a yes taken back by a
    correction's "no", with nothing after it that agrees again."""
    before = said[: len(said) - len(meant)] if said.endswith(meant) else ""
    if not before or not _NO_THEN_MARKERS.search(before):
        return False
    first = before_correction(said)
    return polarity(first)[0] is Polarity.YES and not _RE_AGREES.search(meant)


def retracts(text: str) -> bool:
    """ "No, that's not what I said": the person takes back what the robot understood."""
    return bool(_NOT_WHAT_I_SAID.search(text))


def _ordinal(words: str) -> re.Pattern[str]:
    """An ordinal that picks a pending step ("the first", "second one", "Last, yes"), not
    one that orders work ("fetch the scissors first", "first fold the flap")."""
    return re.compile(
        rf"\b(?:the|that|this|a) (?:very )?(?:{words})\b|"
        rf"\b(?:{words}) (?:one|ones|bit|part|step|thing|item|task|job|of them|two|three)\b|"
        rf"^(?:{words})(?:$|[,.!?;]| (?:yes|no|ok|sure|fine|please|i|you)\b)|"
        # a list of them: "first and third, yes", "second and last"
        rf"\b(?:{words}) and (?:the )?(?:{_PLACES})\b|\b(?:{_PLACES}) and (?:the )?(?:{words})\b"
    )


_PLACES = "first|former|1st|second|2nd|third|3rd|last|latter|final"


_ORDINALS = (
    (_ordinal("first|former|1st"), 0),
    (_ordinal("second|2nd"), 1),
    (_ordinal("third|3rd"), 2),
    (_ordinal("last|latter|final"), -1),
    (re.compile(r"\bmiddle\b"), "middle"),
)
_FIRST_N = gated(r"\b(?:first|last) (two|three|2|3)\b")
_EXCEPT = gated(
    r"\b(?:all but|everything but|everything except|all except|except|but not|apart from|"
    r"other than)\b"
)
_OTHER_ONE = gated(r"\bthe other (?:one|bit|part|step)\b")


def picks(text: str, pending: tuple[int, ...]) -> tuple[int, ...] | None:
    """The pending steps a line picks out by position ("the second one", "the first two",
    "all but the last", "the former"), in the order asked; ``None`` when it names no position."""
    if len(pending) < 2:
        return None
    n = _FIRST_N.search(text)
    if n:
        k = {"two": 2, "three": 3}.get(n.group(1)) or int(n.group(1))
        chosen = pending[:k] if n.group(0).startswith("first") else pending[-k:]
        return _except(text, pending, chosen)
    named: list[int] = []
    for pattern, at in _ORDINALS:
        if pattern.search(text):
            if at == "middle":
                if len(pending) == 3:
                    named.append(pending[1])
            elif isinstance(at, int) and -len(pending) <= at < len(pending):
                named.append(pending[at])
    if not named:
        return None
    return _except(text, pending, tuple(dict.fromkeys(named)))


def _except(text: str, pending: tuple[int, ...], named: tuple[int, ...]) -> tuple[int, ...]:
    if _EXCEPT.search(text):
        return tuple(s for s in pending if s not in named)
    return named


def other_one(text: str) -> bool:
    """ "the other one": of two pending steps, the one the line does not name."""
    return bool(_OTHER_ONE.search(text))
