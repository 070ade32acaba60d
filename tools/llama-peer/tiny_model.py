#!/usr/bin/env python3
"""Write a tiny qwen2-architecture GGUF model with random weights.

The model exists to test wiring against a real llama.cpp server: HTTP,
concurrent slots, grammar-constrained JSON answers, the guard, record and
replay. It knows nothing; its answers are noise shaped by the grammar.

The tokenizer (vocabulary, merges, ChatML chat template) is copied from the
vocab-only file llama.cpp ships, models/ggml-vocab-qwen2.gguf. The weights
are drawn from a seeded generator, so the same arguments always give the
same file. Nothing is downloaded.

A model with purely random weights rarely ends a string or a number, so its
answers run into the token limit. --bias TOKEN=LOGIT raises (or lowers) the
output logit of one vocabulary token at every position. It works through a
constant channel: dimension 0 of every token embedding is a large constant,
no layer reads or writes it, the final norm scales it to about 1 at every
position, and the output row of each biased token carries its bias in that
column. The defaults favour the quote
(which closes a string) and the digit 0 (after which a JSON integer must end),
and disfavour tokens of whitespace only, which the JSON grammar allows
between any two tokens and a random model would otherwise pile up.

The vocabulary is cut to its first --vocab-size tokens (4 096) and their
merges, which is a tokenizer of its own: llama-server checks the answer's
grammar against every token of the vocabulary whenever the model's top
token is not valid, and with all 151 936 tokens that check was most of a
request's time. Short tokens let a random model string lone bytes into
text that is not UTF-8, which the server refuses to parse (HTTP 500), so
the tokens that are not whole UTF-8 characters are disfavoured too.
"""
import argparse
import sys

import numpy as np

try:
    import gguf
except ImportError:
    sys.exit("tiny_model.py: the gguf package (gguf-py from the llama.cpp tree) is not on PYTHONPATH")

N_LAYER = 2
N_EMBD = 128
N_HEAD = 4
N_FF = 256
CONTEXT = 32768
VOCAB_SIZE = 4096
# The constant channel's value: large enough that it sets the RMS of every
# position, so the norms scale it back to the same value everywhere and the
# biases keep their size; the norms' weights on the other dimensions undo
# that dilution, so the layers still see inputs of about unit size.
CONSTANT = 30.0
SCALE = 0.5  # the size of a token embedding's other dimensions
NORM_GAIN = CONSTANT / (np.sqrt(N_EMBD) * SCALE)


def read_vocab(path):
    reader = gguf.GGUFReader(path)
    fields = reader.fields

    def value(key):
        if key not in fields:
            return None
        return fields[key].contents()

    return {
        "model": value("tokenizer.ggml.model"),
        "pre": value("tokenizer.ggml.pre"),
        "tokens": value("tokenizer.ggml.tokens"),
        "token_type": value("tokenizer.ggml.token_type"),
        "merges": value("tokenizer.ggml.merges"),
        "bos": value("tokenizer.ggml.bos_token_id"),
        "eos": value("tokenizer.ggml.eos_token_id"),
        "pad": value("tokenizer.ggml.padding_token_id"),
        "chat_template": value("tokenizer.chat_template"),
    }


def truncate_vocab(vocab, size):
    """The first @p size tokens of a byte-level BPE vocabulary, and the
    special tokens renumbered after them.

    In the qwen2 vocabulary token 256 + k is the result of merge k, so the
    first 256 + k tokens with the first k merges are a complete tokenizer
    of its own: every text still tokenizes (into shorter pieces), and
    nothing refers to a token that is gone. The special tokens (the chat
    template's <|im_start|> and <|im_end|>, <|endoftext|>) keep their text
    and move to the end; the padding entries are dropped."""
    tokens, types, merges = vocab["tokens"], vocab["token_type"], vocab["merges"]
    normal = [i for i, t in enumerate(types) if t == 1]
    if size >= len(normal):
        return vocab
    if size <= 256 or normal[:size] != list(range(size)):
        raise SystemExit(f"tiny_model.py: --vocab-size {size}: expected more than 256, and a vocabulary whose "
                         "ordinary tokens come first")
    for k, m in enumerate(merges[: size - 256]):
        if m.replace(" ", "", 1) != tokens[256 + k]:
            raise SystemExit(f"tiny_model.py: --vocab-size: merge {k} ({m!r}) does not make token {256 + k}; "
                             "this vocabulary cannot be cut")
    special = [i for i, t in enumerate(types) if t == 3]
    new_id = {old: size + n for n, old in enumerate(special)}
    out = dict(vocab)
    out["tokens"] = tokens[:size] + [tokens[i] for i in special]
    out["token_type"] = list(types[:size]) + [types[i] for i in special]
    out["merges"] = merges[: size - 256]
    for key in ("bos", "eos", "pad"):
        if vocab[key] is not None:
            if int(vocab[key]) not in new_id:
                raise SystemExit(f"tiny_model.py: --vocab-size: the {key} token {vocab[key]} is not a special token")
            out[key] = new_id[int(vocab[key])]
    return out


def byte_decoder():
    """Byte-level BPE's map from the printable stand-in of each byte back to
    the byte (the inverse of GPT-2's bytes_to_unicode)."""
    keep = list(range(ord("!"), ord("~") + 1)) + list(range(ord("\u00a1"), ord("\u00ac") + 1)) + \
        list(range(ord("\u00ae"), ord("\u00ff") + 1))
    chars = keep[:]
    n = 0
    for b in range(256):
        if b not in keep:
            keep.append(b)
            chars.append(256 + n)
            n += 1
    return {chr(c): b for b, c in zip(keep, chars)}


def partial_characters(tokens, types):
    """The ordinary tokens whose bytes are not whole UTF-8 characters: a
    lone lead or continuation byte, or a piece of a character cut by a
    merge."""
    decode = byte_decoder()
    out = []
    for i, (t, kind) in enumerate(zip(tokens, types)):
        if kind != 1 or not t:
            continue
        try:
            bytes(decode[ch] for ch in t).decode("utf-8")
        except (KeyError, UnicodeDecodeError):
            out.append(i)
    return out


def parse_bias(text, index_of):
    token, sep, logit = text.rpartition("=")
    if not sep or token not in index_of:
        raise SystemExit(f"tiny_model.py: --bias {text!r}: expected TOKEN=LOGIT with a token of the vocabulary")
    try:
        return index_of[token], float(logit)
    except ValueError:
        raise SystemExit(f"tiny_model.py: --bias {text!r}: the logit is not a number")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vocab", required=True, help="models/ggml-vocab-qwen2.gguf of the llama.cpp tree")
    ap.add_argument("--out", required=True, help="the GGUF file to write")
    ap.add_argument("--seed", type=int, default=20260101)
    ap.add_argument("--vocab-size", type=int, default=VOCAB_SIZE,
                    help=f"ordinary tokens kept of the vocabulary (default {VOCAB_SIZE}; 0: all)")
    ap.add_argument("--bias", action="append", default=None,
                    help='TOKEN=LOGIT, repeatable; TOKEN as the vocabulary spells it (default: \'"=8\' and \'0=4\')')
    ap.add_argument("--whitespace-bias", type=float, default=-10.0,
                    help="added to the logit of every token made of whitespace only (default -10)")
    ap.add_argument("--partial-bias", type=float, default=-20.0,
                    help="added to the logit of every token that is not made of whole UTF-8 characters (default -20)")
    args = ap.parse_args()

    vocab = read_vocab(args.vocab)
    if args.vocab_size:
        vocab = truncate_vocab(vocab, args.vocab_size)
    tokens = vocab["tokens"]
    if not tokens:
        sys.exit(f"tiny_model.py: {args.vocab}: no tokenizer.ggml.tokens")
    n_vocab = len(tokens)
    index_of = {t: i for i, t in enumerate(tokens)}
    biases = [parse_bias(b, index_of) for b in (args.bias if args.bias is not None else ['"=8', "0=4"])]
    # Byte-level BPE spells a space, a newline and a tab as these three.
    blank = [i for i, t in enumerate(tokens) if t and all(ch in "\u0120\u010a\u0109" for ch in t)]
    if args.whitespace_bias:
        taken = {t for t, _ in biases}
        biases += [(i, args.whitespace_bias) for i in blank if i not in taken]
    partial = partial_characters(tokens, vocab["token_type"]) if args.partial_bias else []
    if partial:
        taken = {t for t, _ in biases}
        biases += [(i, args.partial_bias) for i in partial if i not in taken]

    rng = np.random.default_rng(args.seed)

    def normal(shape, std):
        return (rng.standard_normal(shape) * std).astype(np.float32)

    head_dim = N_EMBD // N_HEAD
    tensors = {}
    embd = normal((n_vocab, N_EMBD), SCALE)
    embd[:, 0] = CONSTANT  # the constant channel the biases ride on
    tensors["token_embd.weight"] = embd
    def reading(shape, std):
        # An input projection: it does not read the constant channel either,
        # or every position would see the same large input and the model
        # would give one answer whatever the prompt.
        w = normal(shape, std)
        w[:, 0] = 0.0
        return w

    for i in range(N_LAYER):
        p = f"blk.{i}."
        tensors[p + "attn_norm.weight"] = np.full(N_EMBD, NORM_GAIN, dtype=np.float32)
        # Large query and key weights make attention peaked, so what an answer
        # says depends on particular tokens of the prompt, not on its average.
        tensors[p + "attn_q.weight"] = reading((N_EMBD, N_EMBD), 2.0 / np.sqrt(N_EMBD))
        tensors[p + "attn_q.bias"] = np.zeros(N_EMBD, dtype=np.float32)
        tensors[p + "attn_k.weight"] = reading((N_EMBD, N_EMBD), 2.0 / np.sqrt(N_EMBD))
        tensors[p + "attn_k.bias"] = np.zeros(N_EMBD, dtype=np.float32)
        tensors[p + "attn_v.weight"] = reading((N_EMBD, N_EMBD), 1.0 / np.sqrt(N_EMBD))
        tensors[p + "attn_v.bias"] = np.zeros(N_EMBD, dtype=np.float32)
        out = normal((N_EMBD, N_EMBD), 0.5 / np.sqrt(N_EMBD))
        out[0, :] = 0.0  # no layer writes to the constant channel
        tensors[p + "attn_output.weight"] = out
        tensors[p + "ffn_norm.weight"] = np.full(N_EMBD, NORM_GAIN, dtype=np.float32)
        tensors[p + "ffn_gate.weight"] = reading((N_FF, N_EMBD), 1.0 / np.sqrt(N_EMBD))
        tensors[p + "ffn_up.weight"] = reading((N_FF, N_EMBD), 1.0 / np.sqrt(N_EMBD))
        down = normal((N_EMBD, N_FF), 0.5 / np.sqrt(N_FF))
        down[0, :] = 0.0
        tensors[p + "ffn_down.weight"] = down
    norm = np.full(N_EMBD, NORM_GAIN, dtype=np.float32)
    norm[0] = 1.0 / np.sqrt(N_EMBD)  # the channel comes out of the final norm at about 1
    tensors["output_norm.weight"] = norm
    output = normal((n_vocab, N_EMBD), 0.1)
    output[:, 0] = 0.0
    for token, logit in biases:
        output[token, 0] = logit
    tensors["output.weight"] = output

    w = gguf.GGUFWriter(args.out, "qwen2")
    w.add_name("tiny random-weight qwen2 (a wiring test, not a model)")
    w.add_block_count(N_LAYER)
    w.add_context_length(CONTEXT)
    w.add_embedding_length(N_EMBD)
    w.add_feed_forward_length(N_FF)
    w.add_head_count(N_HEAD)
    w.add_head_count_kv(N_HEAD)
    w.add_rope_freq_base(1000000.0)
    w.add_layer_norm_rms_eps(1e-6)
    w.add_file_type(0)  # all F32
    w.add_tokenizer_model(vocab["model"])
    if vocab["pre"]:
        w.add_tokenizer_pre(vocab["pre"])
    w.add_token_list(tokens)
    w.add_token_types(vocab["token_type"])
    if vocab["merges"]:
        w.add_token_merges(vocab["merges"])
    for key, add in (("bos", w.add_bos_token_id), ("eos", w.add_eos_token_id), ("pad", w.add_pad_token_id)):
        if vocab[key] is not None:
            add(int(vocab[key]))
    if vocab["chat_template"]:
        w.add_chat_template(vocab["chat_template"])
    for name, data in tensors.items():
        w.add_tensor(name, data)
    w.write_header_to_file()
    w.write_kv_data_to_file()
    w.write_tensors_to_file()
    w.close()
    size = sum(t.nbytes for t in tensors.values())
    print(f"tiny_model.py: {args.out}: {N_LAYER} layers, n_embd {N_EMBD}, {N_HEAD} heads, n_ff {N_FF}, "
          f"{n_vocab} tokens, {size / 1e6:.1f} MB of F32 weights, biases "
          + ", ".join(f"{tokens[t]!r}={b:g}" for t, b in biases if t not in blank and t not in set(partial))
          + (f", {len(blank)} whitespace tokens={args.whitespace_bias:g}" if args.whitespace_bias else "")
          + (f", {len(partial)} tokens of partial characters={args.partial_bias:g}" if partial else ""))


if __name__ == "__main__":
    main()
