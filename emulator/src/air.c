/*
 * air.c — the radio medium between the bench's radio parts.
 *
 * A packet put on the air at the sender's present reaches every other radio when its on-air time
 * has passed (delivered with lle_event_post, so across boards it is causal like any link: on-air
 * times are tens of µs, above any quantum the bench allows). A seeded fault plan may drop, delay
 * or corrupt (clear crc_ok) packets; explicit packet numbers can be dropped too. Every packet is
 * kept in a trace (for python-can: harness/ledloc/emu/air.py), and packets can be injected from outside.
 *
 * Bursty loss follows the Gilbert-Elliott channel: a two-state Markov chain stepped once per packet
 * (good -> bad with p_enter, bad -> good with p_leave), a packet in the bad state lost with
 * loss_in_burst. In the long run the chain is bad a fraction p_enter / (p_enter + p_leave) of the
 * packets, in runs of 1 / p_leave packets on average. Its draws come after the independent drop and
 * corrupt draws of the same packet, from the same seeded stream, and only while the model is on, so
 * a plan without bursts draws exactly what it did before they existed.
 *
 * A muted radio (a robot absent, out of range or powered off) is neither heard nor hears: its packets
 * are traced DROPPED | MUTED and reach no one, and nothing is delivered to it (checked again when a
 * packet in flight arrives). A packet whose every would-be receiver is muted is traced the same way.
 * Every packet draws its fault-plan numbers whatever is muted, so muting one radio does not change
 * the fates drawn for the others' packets.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "nrf24.h"
#include "bench_internal.h"

/* nRF24L01+ Product Specification §7.3: preamble 1 byte, address 3..5, 9-bit control field,
 * payload, CRC 1..2 bytes; the shortest packet is 1+3+0+1 bytes + 9 bits at 2 Mbps. */
#define AIR_CONTROL_BITS 9u
#define AIR_PREAMBLE_BYTES 1u
#define AIR_MIN_AIRTIME_NS ((8u * (AIR_PREAMBLE_BYTES + 3u + 0u + 1u) + AIR_CONTROL_BITS) * 1000000ull / 2000u)

uint64_t lle_air_min_latency_ns(void)
{
	return AIR_MIN_AIRTIME_NS;
}

uint64_t lle_air_airtime_ns(const lle_air_packet_t *p)
{
	uint64_t bits = 8u * (AIR_PREAMBLE_BYTES + p->address_width + p->len + p->crc_bytes) + AIR_CONTROL_BITS;
	return bits * 1000000ull / p->rate_kbps; /* kbps: bits * 1e6 / (rate * 1e3) ns */
}

/* xorshift64*: the fault plan's own random stream, seeded from the bench seed. */
static double air_random(lle_air_t *air)
{
	air->rng ^= air->rng >> 12;
	air->rng ^= air->rng << 25;
	air->rng ^= air->rng >> 27;
	return (double)((air->rng * 0x2545F4914F6CDD1Dull) >> 11) / (double)(1ull << 53);
}

typedef struct delivery {
	lle_air_radio_t *to;
	lle_air_packet_t packet;
	struct delivery *next; /* all deliveries in flight, freed with the bench */
} delivery_t;

/* Event on the receiver's board: the packet's last bit has arrived. */
static void deliver(lle_board_t *board, uint32_t value, void *ctx)
{
	(void)board;
	(void)value;
	delivery_t *d = ctx;
	if (!d->to->muted)
		nrf24_air_receive(d->to->state, &d->packet);
	d->to = NULL; /* done: reclaimed below or with the bench */
}

static delivery_t *new_delivery(lle_air_t *air)
{
	for (delivery_t *d = air->deliveries; d; d = d->next)
		if (!d->to)
			return d;
	delivery_t *d = calloc(1, sizeof(*d));
	if (d) {
		d->next = air->deliveries;
		air->deliveries = d;
	}
	return d;
}

static int record(lle_bench_t *bench, const lle_air_packet_t *p, const char *from, uint64_t start, uint64_t end,
                  uint8_t fate)
{
	lle_air_t *air = &bench->air;
	if (air->trace_len == air->trace_cap) {
		size_t cap = air->trace_cap ? 2 * air->trace_cap : 256;
		lle_air_record_t *t = realloc(air->trace, cap * sizeof(*t));
		if (!t)
			return lle_fail(bench, LLE_ERR_SYS, "out of memory tracing the air");
		air->trace = t;
		air->trace_cap = cap;
	}
	lle_air_record_t *r = &air->trace[air->trace_len++];
	*r = (lle_air_record_t){.start_ns = start, .end_ns = end, .packet = *p, .fate = fate, .number = air->packets};
	snprintf(r->from, sizeof(r->from), "%s", from);
	return LLE_OK;
}

static bool explicit_drop(const lle_air_t *air, uint64_t number)
{
	for (size_t i = 0; i < air->drop_count; i++)
		if (air->drop_numbers[i] == number)
			return true;
	return false;
}

/* The burst model's step for one packet: is it lost in a burst? */
static bool burst_lost(lle_air_t *air)
{
	if (!air->burst_enter && !air->burst_leave && !air->burst_loss)
		return false; /* off */
	double u = air_random(air);
	air->burst_bad = air->burst_bad ? u >= air->burst_leave : u < air->burst_enter;
	return air->burst_bad && air_random(air) < air->burst_loss;
}

/* Is the packet kept from everyone by muting: a muted sender, or radios to hear it all muted? */
static bool muted_away(const lle_air_t *air, const lle_air_radio_t *sender)
{
	if (sender && sender->muted)
		return true;
	int receivers = 0;
	for (int i = 0; i < air->radio_count; i++) {
		if (&air->radios[i] == sender)
			continue;
		if (!air->radios[i].muted)
			return false;
		receivers++;
	}
	return receivers > 0;
}

/* Put a packet on the air from `sender` (NULL: injected from outside) at time now. */
static void broadcast(lle_bench_t *bench, lle_air_radio_t *sender, const lle_air_packet_t *sent, uint64_t now,
                      uint64_t airtime)
{
	lle_air_t *air = &bench->air;
	air->packets++;
	lle_air_packet_t packet = *sent;
	uint8_t fate = 0;
	if (explicit_drop(air, air->packets) || air_random(air) < air->drop_probability)
		fate |= LLE_AIR_DROPPED;
	if (air_random(air) < air->corrupt_probability) {
		fate |= LLE_AIR_CORRUPTED;
		packet.crc_ok = 0;
	}
	if (burst_lost(air))
		fate |= LLE_AIR_DROPPED | LLE_AIR_BURST;
	if (muted_away(air, sender))
		fate |= LLE_AIR_DROPPED | LLE_AIR_MUTED;
	uint64_t arrival = now + airtime + air->delay_ns;
	if (air->delay_ns)
		fate |= LLE_AIR_DELAYED;
	record(bench, &packet, sender ? sender->name : "injected", now, arrival, fate);
	if (fate & LLE_AIR_DROPPED)
		return;
	for (int i = 0; i < air->radio_count; i++) {
		lle_air_radio_t *to = &air->radios[i];
		if (to == sender || to->muted)
			continue;
		delivery_t *d = new_delivery(air);
		if (!d) {
			lle_fail(bench, LLE_ERR_SYS, "out of memory delivering a packet");
			return;
		}
		d->to = to;
		d->packet = packet;
		lle_event_post(to->board, arrival, deliver, d, 0);
	}
}

/* The longest packet: 250 kbps, 5-byte address, 32-byte payload, 2-byte CRC (§7.3, §7.7). */
#define AIR_MAX_AIRTIME_NS ((8u * (AIR_PREAMBLE_BYTES + 5u + 32u + 2u) + AIR_CONTROL_BITS) * 1000000ull / 250u)

static bool overlaps(uint64_t a_from, uint64_t a_to, uint64_t b_from, uint64_t b_to)
{
	return a_from <= b_to && b_from < a_to;
}

/* env->air.carrier of a radio part: its constant carrier starts (channel >= 0) or stops (-1). */
static void radio_carrier(void *ctx, int channel)
{
	lle_air_radio_t *radio = ctx;
	uint64_t now = lle_board_time(radio->board);
	if (radio->carrier.channel >= 0) {
		radio->last_carrier = radio->carrier;
		radio->last_carrier.to_ns = now;
	}
	radio->carrier = (lle_air_carrier_t){.channel = channel, .from_ns = now, .to_ns = UINT64_MAX};
}

static bool carrier_on(const lle_air_carrier_t *c, uint8_t channel, uint64_t from_ns, uint64_t to_ns)
{
	return c->channel == channel && overlaps(c->from_ns, c->to_ns, from_ns, to_ns);
}

/* env->air.sense of a radio part: another radio's packet (as traced, not muted) or carrier on the
 * channel within [from_ns, to_ns]. A sender on a board less than one quantum behind may not have put
 * a packet that starts in the last quantum on the air yet: it is seen from the next read on. */
static int radio_sense(void *ctx, uint8_t channel, uint64_t from_ns, uint64_t to_ns)
{
	lle_air_radio_t *me = ctx;
	lle_air_t *air = &me->board->bench->air;
	for (int i = 0; i < air->radio_count; i++) {
		const lle_air_radio_t *other = &air->radios[i];
		if (other != me && !other->muted && (carrier_on(&other->carrier, channel, from_ns, to_ns) ||
		                                     carrier_on(&other->last_carrier, channel, from_ns, to_ns)))
			return 1;
	}
	for (size_t i = air->trace_len; i-- > 0;) {
		const lle_air_record_t *r = &air->trace[i];
		if (r->start_ns + AIR_MAX_AIRTIME_NS + air->delay_ns < from_ns)
			break; /* records are in start order: none before this one reaches the window */
		if (r->packet.channel == channel && !(r->fate & LLE_AIR_MUTED) && strcmp(r->from, me->name) != 0 &&
		    overlaps(r->start_ns, r->end_ns, from_ns, to_ns))
			return 1;
	}
	return 0;
}

/* env->air.transmit of a radio part. */
static void radio_transmit(void *ctx, const lle_air_packet_t *packet, uint64_t airtime_ns)
{
	lle_air_radio_t *radio = ctx;
	broadcast(radio->board->bench, radio, packet, lle_board_time(radio->board), airtime_ns);
}

lle_air_port_t lle_air_join(lle_bench_t *bench, lle_board_t *board, const char *name, void *state)
{
	lle_air_t *air = &bench->air;
	if (air->radio_count == LLE_MAX_RADIOS) {
		lle_fail(bench, LLE_ERR_ARG, "at most %d radios on one air", LLE_MAX_RADIOS);
		return (lle_air_port_t){0};
	}
	lle_air_radio_t *radio = &air->radios[air->radio_count++];
	*radio = (lle_air_radio_t){.board = board, .state = state, .carrier = {.channel = -1},
	                           .last_carrier = {.channel = -1}};
	snprintf(radio->name, sizeof(radio->name), "%s", name);
	return (lle_air_port_t){.ctx = radio, .transmit = radio_transmit, .carrier = radio_carrier,
	                        .sense = radio_sense};
}

void lle_air_seed(lle_bench_t *bench)
{
	bench->air.rng = lle_part_mix(bench->seed ^ 0xA1Bull) | 1;
}

void lle_air_free(lle_bench_t *bench)
{
	for (delivery_t *d = bench->air.deliveries, *next; d; d = next) {
		next = d->next;
		free(d);
	}
	free(bench->air.trace);
	free(bench->air.drop_numbers);
	memset(&bench->air, 0, sizeof(bench->air));
}

/* --- public API ---------------------------------------------------------------------------- */

int lle_air_set_faults(lle_bench_t *bench, double drop_probability, double corrupt_probability, uint64_t delay_ns)
{
	if (!(drop_probability >= 0 && drop_probability <= 1) || !(corrupt_probability >= 0 && corrupt_probability <= 1))
		return lle_fail(bench, LLE_ERR_ARG, "fault probabilities must lie in [0, 1]");
	bench->air.drop_probability = drop_probability;
	bench->air.corrupt_probability = corrupt_probability;
	bench->air.delay_ns = delay_ns;
	return LLE_OK;
}

int lle_air_set_bursts(lle_bench_t *bench, double p_enter, double p_leave, double loss_in_burst)
{
	const struct {
		const char *name;
		double value;
	} args[] = {{"p_enter", p_enter}, {"p_leave", p_leave}, {"loss_in_burst", loss_in_burst}};
	for (size_t i = 0; i < sizeof(args) / sizeof(args[0]); i++)
		if (!(args[i].value >= 0 && args[i].value <= 1))
			return lle_fail(bench, LLE_ERR_ARG, "burst model: %s must be a probability in [0, 1], got %g",
			                args[i].name, args[i].value);
	bench->air.burst_enter = p_enter;
	bench->air.burst_leave = p_leave;
	bench->air.burst_loss = loss_in_burst;
	bench->air.burst_bad = false; /* a new plan starts in the good state */
	return LLE_OK;
}

int lle_air_set_muted(lle_bench_t *bench, const char *radio_part, int muted)
{
	lle_air_t *air = &bench->air;
	char names[LLE_MAX_RADIOS * (LLE_NAME_LEN + 2)] = "";
	for (int i = 0; i < air->radio_count; i++) {
		if (radio_part && strcmp(air->radios[i].name, radio_part) == 0) {
			air->radios[i].muted = muted != 0;
			return LLE_OK;
		}
		strcat(names, i ? ", " : "");
		strcat(names, air->radios[i].name);
	}
	return lle_fail(bench, LLE_ERR_ARG, "no radio part '%s' on the air (radios: %s)", radio_part ? radio_part : "",
	                air->radio_count ? names : "none");
}

int lle_air_drop_packets(lle_bench_t *bench, const uint64_t *numbers, size_t count)
{
	uint64_t *copy = count ? malloc(count * sizeof(*copy)) : NULL;
	if (count && !copy)
		return lle_fail(bench, LLE_ERR_SYS, "out of memory for the drop list");
	if (count)
		memcpy(copy, numbers, count * sizeof(*copy));
	free(bench->air.drop_numbers);
	bench->air.drop_numbers = copy;
	bench->air.drop_count = count;
	return LLE_OK;
}

int lle_air_inject(lle_bench_t *bench, const lle_air_packet_t *packet)
{
	if (!packet->rate_kbps || packet->address_width < 3 || packet->address_width > AIR_MAX_ADDRESS ||
	    packet->len > AIR_MAX_PAYLOAD)
		return lle_fail(bench, LLE_ERR_ARG, "injected packet: bad rate, address width or length");
	broadcast(bench, NULL, packet, lle_bench_now_ns(bench), lle_air_airtime_ns(packet));
	return bench->status;
}

size_t lle_air_trace(const lle_bench_t *bench, lle_air_record_t *out, size_t first, size_t max)
{
	const lle_air_t *air = &bench->air;
	if (first >= air->trace_len)
		return 0;
	size_t n = air->trace_len - first < max ? air->trace_len - first : max;
	memcpy(out, air->trace + first, n * sizeof(*out));
	return n;
}

size_t lle_air_record_size(void)
{
	return sizeof(lle_air_record_t);
}
