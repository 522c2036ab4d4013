function mpc = matpower_features
% A small hand-written MATPOWER case with every branch form the import converts: a line, two
% parallel lines, an off-nominal transformer with line charging, a phase shifter (TAP 0,
% SHIFT ≠ 0), a tap changer with a phase shift, a branch out of service; bus shunts, a
% generator at a PQ bus, unlimited reactive limits (Inf), an isolated bus, commas and a
% continued line.

mpc.version = '2';
mpc.baseMVA = 100;

%% bus data
%	bus_i	type	Pd	Qd	Gs	Bs	area	Vm	Va	baseKV	zone	Vmax	Vmin
mpc.bus = [
	1	3	0	0	0	0	1	1.02	0	230	1	1.1	0.9;
	2	2	20	5	0	0	1	1.01	0	230	1	1.1	0.9;
	3	1	60	20	0	15	1	1	0	230	1	1.1	0.9;
	4	1	40, 10, 2, -5, 1, 1, 0, 115, 1, 1.1, 0.9;
	5	1	30	12	0	0	1	1	0	115	1	1.1	0.9;
	6	4	0	0	0	0	1	1	0	115	1	1.1	0.9;
];

%% generator data
%	bus	Pg	Qg	Qmax	Qmin	Vg	mBase	status	Pmax	Pmin
mpc.gen = [
	1	0	0	Inf	-Inf	1.02	100	1	300	0;
	2	80	0	60	-30	1.01	50	1	100	0;
	5	10	3	0	0	1	20	1	12	0;
	2	0	0	10	-10	1.01	30	0	40	0;
];

%% branch data
%	fbus	tbus	r	x	b	rateA	rateB	rateC	ratio	angle	status
mpc.branch = [
	1	2	0.01	0.08	0.04	200	200	200	0	0	1;
	1	3	0.02	0.12	0.06	0	0	0	0	0	1;
	2	3	0.015	0.1	0.05	150	150	150	0	0	1;
	2	3	0.015	0.1	0.05	150	150	150	0	0	1;
	3	4	0.002	0.06	0.02	100	100	100	0.975	0	1;
	2	4	0	0.08	0	100	100	100	0	-3	1;
	4	5	0.01	0.05	0.01	80	80	80	1.02	2.5	1;
	3	5	0.05 ...  resistance, then the reactance on the next line
		0.2	0	50	50	50	0	0	0;
];
