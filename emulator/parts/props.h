/*
 * props.h — the values of a part's runtime properties (lle_part_set words, part.h's set hook), parsed
 * the same way for every kind: numbers, closed ranges, and lists "i[:v],..." or "none".
 */
#ifndef LEDLOC_PROPS_H
#define LEDLOC_PROPS_H

#include <stdbool.h>
#include <stddef.h>

/* The whole of text[0..len) is a decimal integer / a finite number. */
bool props_long(const char *text, size_t len, long *out);
bool props_double(const char *text, size_t len, double *out);

/* key=value with value a finite number in [low, high] (high HUGE_VAL: no upper bound); -1 with a reason
 * naming the key and the range in err. */
int props_real(const char *key, const char *value, double low, double high, double *out, char *err,
               size_t err_len);

/* What a list property holds: items "<index>" or "<index>:<value>", each index at most once. */
typedef struct props_list_spec {
	const char *key;             /* "stuck" */
	const char *index_name;      /* "bit": what an index counts */
	long index_count;            /* indices 0..index_count-1 */
	const char *value_name;      /* "level", "ohm"; NULL: the items are bare indices */
	double value_min, value_max; /* the value's closed range (value_max HUGE_VAL: no upper bound) */
	bool value_integer;
} props_list_spec_t;

typedef struct props_item {
	long index;
	double value; /* 0 for bare indices */
} props_item_t;

/* Parse a list (or "none": no items) into items[0..spec->index_count); returns the count, or -1 with a
 * reason in err naming the key, the bad item and what the key allows. */
int props_list(const props_list_spec_t *spec, const char *value, props_item_t *items, char *err, size_t err_len);

/* A logic level word: 0, 1, low, high, l, h (any case); -1 for anything else. */
int props_level(const char *text, size_t len);

/* A config key "pull_<input>" (any case) naming one of names[first..last]: a board-file pull resistor
 * on that input. Returns the input's index, or -1 when the key is no such name. */
int props_pull_input(const char *key, size_t key_len, const char *const *names, int first, int last);
/* A config of required real-valued keys: "key=value" words separated by spaces, each key of keys[0..n)
 * exactly once, no other key, each value a finite number >= low[i] (low_open[i]: > low[i]), stored in
 * out[i]. Returns 0, or -1 with a reason naming the key in err. */
typedef struct props_real_key {
	const char *key;
	double low;
	bool low_open;
} props_real_key_t;
int props_config_reals(const char *config, const props_real_key_t *keys, size_t n, double *out, char *err,
                       size_t err_len);

/* err = "unknown property '<key>' (<kind> has: <known>)". Returns -1. */
int props_unknown(const char *key, const char *kind, const char *known, char *err, size_t err_len);

#endif
