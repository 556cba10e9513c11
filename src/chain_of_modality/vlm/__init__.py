"""Model backends behind one small interface, one response cache, and recorded answers for replay.

``make_backend("openai:gpt-4o", env=os.environ, cache_path=...)`` gives a :class:`VLMBackend`;
``backend.complete(messages, stage="force")`` gives a :class:`Reply`; ``complete_parsed`` re-asks
when a reply cannot be parsed. Provider SDKs are imported only when their backend is made.
"""

from chain_of_modality.vlm.base import (
    DEFAULT_MAX_RETRIES,
    DEFAULT_MAX_TOKENS,
    CallLog,
    RetryPolicy,
    UsageReport,
    VLMBackend,
)
from chain_of_modality.vlm.cache import ResponseCache
from chain_of_modality.vlm.errors import (
    CacheError,
    ConversationError,
    MissingAPIKey,
    ModelError,
    ModelRefusal,
    ModelReplyError,
    ModelReplyTruncated,
    ModelReplyUnusable,
    ModelRequestError,
    ModelUnavailable,
    ReplayError,
    UnknownBackendError,
)
from chain_of_modality.vlm.factory import BUILTIN_REASONER, KEY_VARIABLES, PROVIDERS, make_backend
from chain_of_modality.vlm.hosted import DEFAULT_TIMEOUT_S
from chain_of_modality.vlm.messages import ImagePart, Message, Part, TextPart
from chain_of_modality.vlm.reask import complete_parsed
from chain_of_modality.vlm.replay import Recorder, ReplayBackend
from chain_of_modality.vlm.reply import Reply, Usage
from chain_of_modality.vlm.tokens import estimate_tokens

__all__ = [
    "BUILTIN_REASONER",
    "DEFAULT_MAX_RETRIES",
    "DEFAULT_MAX_TOKENS",
    "DEFAULT_TIMEOUT_S",
    "KEY_VARIABLES",
    "PROVIDERS",
    "CacheError",
    "CallLog",
    "ConversationError",
    "ImagePart",
    "Message",
    "MissingAPIKey",
    "ModelError",
    "ModelRefusal",
    "ModelReplyError",
    "ModelReplyTruncated",
    "ModelReplyUnusable",
    "ModelRequestError",
    "ModelUnavailable",
    "Part",
    "Recorder",
    "ReplayBackend",
    "ReplayError",
    "Reply",
    "ResponseCache",
    "RetryPolicy",
    "TextPart",
    "UnknownBackendError",
    "Usage",
    "UsageReport",
    "VLMBackend",
    "complete_parsed",
    "estimate_tokens",
    "make_backend",
]
