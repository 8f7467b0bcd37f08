/*
 * props.c — parsing of part property values (props.h).
 */
#include "props.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define PROPS_NUMBER_LEN 64
#define PROPS_ALLOWED_LEN 128
#define PROPS_RANGE_LEN 48

/* A NUL-terminated copy of text[0..len), or false when it does not fit. */
static bool props_copy(const char *text, size_t len, char *buf, size_t size)
{
	if (len == 0 || len >= size)
		return false;
	memcpy(buf, text, len);
	buf[len] = '\0';
	return true;
}

bool props_long(const char *text, size_t len, long *out)
{
	char buf[PROPS_NUMBER_LEN], *end;
	if (!props_copy(text, len, buf, sizeof(buf)))
		return false;
	errno = 0;
	long v = strtol(buf, &end, 10);
	if (*end || errno == ERANGE)
		return false;
	*out = v;
	return true;
}

bool props_double(const char *text, size_t len, double *out)
{
	char buf[PROPS_NUMBER_LEN], *end;
	if (!props_copy(text, len, buf, sizeof(buf)))
		return false;
	double v = strtod(buf, &end);
	if (*end || !isfinite(v))
		return false;
	*out = v;
	return true;
}

/* "in [low, high]" or ">= low", for reasons. */
static void props_range_text(double low, double high, char *buf, size_t size)
{
	if (isinf(high))
		snprintf(buf, size, ">= %g", low);
	else
		snprintf(buf, size, "in [%g, %g]", low, high);
}

int props_real(const char *key, const char *value, double low, double high, double *out, char *err,
               size_t err_len)
{
	double v;
	char range[PROPS_RANGE_LEN];
	props_range_text(low, high, range, sizeof(range));
	if (!props_double(value, strlen(value), &v) || v < low || v > high) {
		snprintf(err, err_len, "%s: '%s' is not a finite number %s", key, value, range);
		return -1;
	}
	*out = v;
	return 0;
}

/* "stuck=<bit 0..7>:<level in [0, 1]>[,...] or none": what a list key allows, for reasons. */
static void props_allowed(const props_list_spec_t *spec, char *buf, size_t size)
{
	char value[PROPS_ALLOWED_LEN] = "";
	if (spec->value_name) {
		char range[PROPS_RANGE_LEN];
		props_range_text(spec->value_min, spec->value_max, range, sizeof(range));
		snprintf(value, sizeof(value), ":<%s%s %s>", spec->value_integer ? "integer " : "", spec->value_name,
		         range);
	}
	snprintf(buf, size, "%s=<%s 0..%ld>%s[,...] or %s=none", spec->key, spec->index_name, spec->index_count - 1,
	         value, spec->key);
}

/* One item text[0..len) of a list; false with the reason (without the allowed text) in why. */
static bool props_item(const props_list_spec_t *spec, const char *text, size_t len, props_item_t *item,
                       char *why, size_t why_len)
{
	const char *colon = memchr(text, ':', len);
	size_t index_len = colon ? (size_t)(colon - text) : len;
	if (!props_long(text, index_len, &item->index) || item->index < 0 || item->index >= spec->index_count) {
		snprintf(why, why_len, "'%.*s' is not a %s 0..%ld", (int)index_len, text, spec->index_name,
		         spec->index_count - 1);
		return false;
	}
	item->value = 0;
	if (!spec->value_name != !colon) {
		snprintf(why, why_len, "'%.*s' %s", (int)len, text, colon ? "takes no ':<value>'" : "needs ':<value>'");
		return false;
	}
	if (!colon)
		return true;
	const char *value = colon + 1;
	size_t value_len = len - index_len - 1;
	double v;
	bool ok = props_double(value, value_len, &v) && v >= spec->value_min && v <= spec->value_max &&
	          (!spec->value_integer || v == floor(v));
	if (!ok) {
		snprintf(why, why_len, "'%.*s' is not a valid %s", (int)value_len, value, spec->value_name);
		return false;
	}
	item->value = v;
	return true;
}

int props_list(const props_list_spec_t *spec, const char *value, props_item_t *items, char *err, size_t err_len)
{
	char allowed[2 * PROPS_ALLOWED_LEN], why[PROPS_ALLOWED_LEN];
	if (strcmp(value, "none") == 0)
		return 0;
	int count = 0;
	size_t len = strlen(value);
	const char *p = value, *end = value + len;
	bool ok = len > 0;
	snprintf(why, sizeof(why), "an empty list");
	while (ok && p <= end) {
		const char *comma = memchr(p, ',', (size_t)(end - p));
		const char *stop = comma ? comma : end;
		if (count == spec->index_count) { /* items has room for one per index */
			snprintf(why, sizeof(why), "more than %ld items", spec->index_count);
			ok = false;
			break;
		}
		ok = props_item(spec, p, (size_t)(stop - p), &items[count], why, sizeof(why));
		for (int i = 0; ok && i < count; i++)
			if (items[i].index == items[count].index) {
				snprintf(why, sizeof(why), "%s %ld is given twice", spec->index_name, items[count].index);
				ok = false;
			}
		count++;
		if (!comma)
			break;
		p = comma + 1;
	}
	if (!ok) {
		props_allowed(spec, allowed, sizeof(allowed));
		snprintf(err, err_len, "%s: %s (allowed: %s)", spec->key, why, allowed);
		return -1;
	}
	return count;
}

int props_unknown(const char *key, const char *kind, const char *known, char *err, size_t err_len)
{
	snprintf(err, err_len, "unknown property '%s' (%s has: %s)", key, kind, known);
	return -1;
}

int props_level(const char *text, size_t len)
{
	static const struct {
		const char *word;
		int level;
	} LEVELS[] = {{"0", 0}, {"1", 1}, {"low", 0}, {"high", 1}, {"l", 0}, {"h", 1}};
	for (size_t i = 0; i < sizeof(LEVELS) / sizeof(LEVELS[0]); i++)
		if (strlen(LEVELS[i].word) == len && strncasecmp(LEVELS[i].word, text, len) == 0)
			return LEVELS[i].level;
	return -1;
}

#define PROPS_PULL_PREFIX "pull_"

int props_pull_input(const char *key, size_t key_len, const char *const *names, int first, int last)
{
	size_t prefix = strlen(PROPS_PULL_PREFIX);
	if (key_len <= prefix || strncasecmp(key, PROPS_PULL_PREFIX, prefix) != 0)
		return -1;
	for (int i = first; i <= last; i++)
		if (strlen(names[i]) == key_len - prefix && strncasecmp(names[i], key + prefix, key_len - prefix) == 0)
			return i;
	return -1;
}

#define PROPS_MAX_CONFIG_KEYS 32

int props_config_reals(const char *config, const props_real_key_t *keys, size_t n, double *out, char *err,
                       size_t err_len)
{
	bool seen[PROPS_MAX_CONFIG_KEYS] = {false};
	if (n > PROPS_MAX_CONFIG_KEYS) {
		snprintf(err, err_len, "a config takes at most %d keys", PROPS_MAX_CONFIG_KEYS);
		return -1;
	}
	for (const char *word = config ? config : ""; *word;) {
		size_t len = strcspn(word, " \t\r\n");
		if (len == 0) {
			word++;
			continue;
		}
		const char *eq = memchr(word, '=', len);
		size_t key_len = eq ? (size_t)(eq - word) : len;
		size_t i = 0;
		while (i < n && !(strlen(keys[i].key) == key_len && strncmp(keys[i].key, word, key_len) == 0))
			i++;
		if (i == n) {
			snprintf(err, err_len, "unknown config key '%.*s'", (int)key_len, word);
			return -1;
		}
		if (!eq || seen[i]) {
			snprintf(err, err_len, "%s: %s", keys[i].key, eq ? "given twice" : "needs a value");
			return -1;
		}
		seen[i] = true;
		double v;
		bool ok = props_double(eq + 1, len - key_len - 1, &v) && (keys[i].low_open ? v > keys[i].low : v >= keys[i].low);
		if (!ok) {
			snprintf(err, err_len, "%s: '%.*s' is not a finite number %s %g", keys[i].key, (int)(len - key_len - 1),
			         eq + 1, keys[i].low_open ? ">" : ">=", keys[i].low);
			return -1;
		}
		out[i] = v;
		word += len;
	}
	for (size_t i = 0; i < n; i++)
		if (!seen[i]) {
			snprintf(err, err_len, "%s: missing required key", keys[i].key);
			return -1;
		}
	return 0;
}
